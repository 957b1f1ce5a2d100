import numpy as np
import pytest

import trackmpc


def small_qp():
    qp = trackmpc.DenseQp(2, 0, 1)
    qp.H = np.eye(2)
    qp.g = np.array([-2.0, -2.0])
    qp.C = np.array([[1.0, 1.0]])
    qp.c_ub = np.array([1.0])
    return qp


def test_dense_active_set_solves_and_reports_kkt():
    qp = small_qp()
    solver = trackmpc.DenseActiveSetSolver(qp)
    assert solver.solve(qp) == trackmpc.Status.Optimal
    sol = solver.solution
    np.testing.assert_allclose(sol.z, [0.5, 0.5], atol=1e-12)
    # Recompute stationarity: Hz + g + C'λ = 0, λ > 0 at the upper bound.
    r = qp.H @ sol.z + qp.g + qp.C.T @ sol.lam_c + sol.lam_z
    assert np.max(np.abs(r)) < 1e-12
    assert sol.lam_c[0] > 0
    assert solver.info.status == trackmpc.Status.Optimal
    # Only vectors are read per solve: a new gradient moves the solution.
    qp.g = np.array([0.0, 0.0])
    assert solver.solve(qp) == trackmpc.Status.Optimal
    np.testing.assert_allclose(solver.solution.z, [0.0, 0.0], atol=1e-12)


def test_infeasible_gives_certificate():
    qp = trackmpc.DenseQp(1, 0, 1)
    qp.H = np.eye(1)
    qp.C = np.array([[1.0]])
    qp.c_lb = np.array([2.0])
    qp.z_ub = np.array([1.0])
    solver = trackmpc.DenseActiveSetSolver(qp)
    assert solver.solve(qp) == trackmpc.Status.PrimalInfeasible
    y = solver.certificate
    assert abs(qp.C.T @ y.lam_c + y.lam_z)[0] < 1e-12
    support = y.lam_c[0] * (qp.c_lb[0] if y.lam_c[0] < 0 else qp.c_ub[0]) + y.lam_z[0] * qp.z_ub[0]
    assert support < 0


def test_bad_input_raises_named_errors():
    qp = small_qp()
    qp.H = np.array([[1.0, 0.0], [0.0, -1.0]])
    with pytest.raises(trackmpc.InvalidArgument, match="H"):
        trackmpc.DenseActiveSetSolver(qp)
    qp = small_qp()
    solver = trackmpc.DenseActiveSetSolver(qp)
    qp.g = np.array([np.nan, 0.0])
    assert solver.solve(qp) == trackmpc.Status.InvalidInput


def test_condenser_round_trip():
    # Double integrator, N = 5, |u| <= 1, regulate x0 = (3, 0).
    N = 5
    dims = [trackmpc.StageDims(2, 1, 0) for _ in range(N)] + [trackmpc.StageDims(2, 0, 0)]
    ocp = trackmpc.OcpQp(dims)
    A = np.array([[1.0, 1.0], [0.0, 1.0]])
    B = np.array([[0.5], [1.0]])
    ocp.A = [A] * N
    ocp.B = [B] * N
    ocp.Q = [np.eye(2)] * (N + 1)
    ocp.R = [np.eye(1)] * N + [np.zeros((0, 0))]
    ocp.u_lb = [np.array([-1.0])] * N + [np.zeros(0)]
    ocp.u_ub = [np.array([1.0])] * N + [np.zeros(0)]
    ocp.x0 = np.array([3.0, 0.0])
    condenser = trackmpc.Condenser(ocp)
    dense = condenser.make_dense(ocp)
    assert dense.nz == N
    solver = trackmpc.DenseActiveSetSolver(dense)
    assert solver.solve(dense) == trackmpc.Status.Optimal
    sol = condenser.expand(ocp, solver.solution)
    for k in range(N):
        np.testing.assert_allclose(sol.x[k + 1], A @ sol.x[k] + B @ sol.u[k], atol=1e-12)
        assert abs(sol.u[k][0]) <= 1 + 1e-12
    assert sol.u[0][0] == pytest.approx(-1.0)  # saturated braking
    # Per-sample update in place.
    ocp.x0 = np.array([0.1, 0.0])
    condenser.update(ocp, dense)
    assert solver.solve(dense) == trackmpc.Status.Optimal
    assert abs(solver.solution.z[0]) < 1
