"""Python bindings of the mpc layer on the seed's double integrator (theory.md B)."""
import numpy as np
import pytest

import trackmpc as t


def di():
    A = np.array([[1.0, 1.0], [0.0, 1.0]])
    B = np.array([[0.0, 0.5], [1.0, 0.5]])
    C = np.array([[1.0, 0.0]])
    return t.LinearModel(A, B, C)


def Z():
    return t.Constraints.symmetric_box(2, 5.0, 2, 0.3)


X0 = np.array([2.91, -1.83])


def test_target_values_and_unreachable():
    target = t.SteadyStateTarget(di(), Z())
    assert target.parametrisation.n_theta == 2
    assert target.parametrisation.steady_state_rank == 3
    res = target.solve(np.array([-2.0]))
    assert res.status == t.Status.Optimal and res.admissible
    np.testing.assert_allclose(res.x_s, [-2.0, 0.0], atol=1e-7)
    np.testing.assert_allclose(res.u_s, [0.0, 0.0], atol=1e-7)
    far = target.solve(np.array([6.0]))
    assert not far.admissible
    np.testing.assert_allclose(far.x_s, [4.95, 0.0], atol=1e-7)
    assert target.solve(np.array([1.0, 2.0])).status == t.Status.InvalidInput


def test_tracking_mpc_fig1_facts():
    s = t.TrackingMpcSettings()
    s.horizon = 3
    mpc = t.TrackingMpc(di(), Z(), s)
    assert mpc.is_feasible(X0, np.array([-2.0]))
    assert not mpc.is_feasible(X0, np.array([4.5]))
    assert mpc.terminal_set_facets(np.array([-2.0])) == 4
    assert mpc.terminal_set_facets(np.array([4.5])) == 5
    V = mpc.feasible_set(np.array([-2.0]))
    assert V.shape[0] == 2 and V.shape[1] >= 4
    res = mpc.control(X0, np.array([-2.0]))
    assert res.status == t.Status.Optimal
    assert res.x_pred.shape == (2, 4) and res.u_pred.shape == (2, 3)
    bad = mpc.control(X0, np.array([4.5]))
    assert bad.status == t.Status.PrimalInfeasible
    assert bad.fallback == t.Fallback.ShiftedPlan
    assert np.all(np.abs(bad.u) <= 0.3 + 1e-12)


def test_mpc_for_tracking_fig2_closed_loop():
    mft = t.MpcForTracking(di(), Z())
    assert mft.gamma_iterations >= 1 and mft.gamma_facets > 4
    ref = t.ReferenceSchedule([0, 31], [np.array([4.5]), np.array([-2.0])])
    trace = t.simulate(mft, di(), X0, ref, 70)
    assert trace.failures == 0
    assert trace.x.shape == (2, 71)
    assert np.max(np.abs(trace.u)) <= 0.3 + 1e-9
    assert np.max(np.abs(trace.x)) <= 5.0 + 1e-9
    assert trace.r_a[0, 0] < 0.0
    np.testing.assert_allclose(trace.x[:, -1], [-2.0, 0.0], atol=1e-4)
    Xt = mft.feasible_set()
    Zs = mft.steady_state_projection()
    assert Zs.shape == (2, 4)
    np.testing.assert_allclose(np.max(Zs[1]), 0.1485, atol=1e-7)
    assert Xt.shape[0] == 2


def test_offset_costs_and_disturbance():
    for kind in (t.OffsetCost.OutputQuadratic, t.OffsetCost.StateOneNorm):
        s = t.MpcForTrackingSettings()
        s.offset = kind
        mft = t.MpcForTracking(di(), Z(), s)
        res = mft.control(np.zeros(2), np.array([1.0]))
        assert res.status == t.Status.Optimal
    dist = t.DisturbanceModel(di().B[:, :1], np.zeros((1, 1)), np.array([0.05]))
    mft = t.MpcForTracking(di(), Z(), t.MpcForTrackingSettings(), dist)
    x = np.zeros(2)
    d = np.array([0.04])
    for _ in range(150):
        res = mft.control(x, np.array([2.0]), d)
        assert res.status == t.Status.Optimal
        x = di().A @ x + di().B @ res.u + dist.Bd @ d
    assert abs(x[0] - 2.0) < 1e-5


def test_bad_inputs_raise():
    s = t.TrackingMpcSettings()
    s.horizon = 0
    with pytest.raises(t.InvalidArgument, match="settings.horizon"):
        t.TrackingMpc(di(), Z(), s)
    s = t.MpcForTrackingSettings()
    s.Q = -np.eye(2)
    with pytest.raises(t.InvalidArgument, match="settings.Q"):
        t.MpcForTracking(di(), Z(), s)
    empty = t.Constraints(np.array([-5.0, -5.0]), np.array([5.0, 5.0]), np.array([0.3, -0.3]),
                          np.array([0.2, 0.3]))
    with pytest.raises(t.InvalidArgument, match="empty"):
        t.MpcForTracking(di(), empty)
    mft = t.MpcForTracking(di(), Z())
    res = mft.control(np.array([np.nan, 0.0]), np.array([1.0]))
    assert res.status == t.Status.InvalidInput
    assert np.all(np.isfinite(res.u))


def test_qp_backends_agree():
    """Each QP backend through both controllers: the seed's loops give the dense inputs (1e-6)."""
    assert t.TrackingMpcSettings().backend == t.QpBackend.DenseActiveSet
    assert t.MpcForTrackingSettings().backend == t.QpBackend.DenseActiveSet
    assert [b.key for b in (t.QpBackend.DenseActiveSet, t.QpBackend.RiccatiIpm,
                            t.QpBackend.OcpSolver)] == ["dense_active_set", "riccati_ipm",
                                                        "ocp_solver"]
    assert t.QpBackend.from_key("riccati_ipm") == t.QpBackend.RiccatiIpm
    with pytest.raises(t.InvalidArgument):
        t.QpBackend.from_key("ipm")
    ref = t.ReferenceSchedule([0, 31], [np.array([4.5]), np.array([-2.0])])
    traces = {}
    for b in (t.QpBackend.DenseActiveSet, t.QpBackend.RiccatiIpm, t.QpBackend.OcpSolver):
        s = t.MpcForTrackingSettings()
        s.backend = b
        traces[b] = t.simulate(t.MpcForTracking(di(), Z(), s), di(), X0, ref, 60)
        assert traces[b].failures == 0
        ts = t.TrackingMpcSettings()
        ts.backend = b
        mpc = t.TrackingMpc(di(), Z(), ts)
        assert mpc.control(X0, np.array([-2.0])).status == t.Status.Optimal
        assert mpc.control(X0, np.array([4.5])).status == t.Status.PrimalInfeasible
    dense = traces[t.QpBackend.DenseActiveSet]
    for b in (t.QpBackend.RiccatiIpm, t.QpBackend.OcpSolver):
        np.testing.assert_allclose(traces[b].u, dense.u, rtol=0, atol=1e-6)
        np.testing.assert_allclose(traces[b].cost, dense.cost, rtol=1e-6, atol=1e-6)
