import numpy as np
import pytest

import trackmpc

A = np.array([[1.0, 1.0], [0.0, 1.0]])
B = np.array([[0.0, 0.5], [1.0, 0.5]])
C = np.array([[1.0, 0.0]])


def test_lqr_seed_example_theory_b2():
    res = trackmpc.lqr(A, B, np.eye(2), np.eye(2))
    K_pub = np.array([[-0.0037158240, -0.5849985932], [-0.5919207731, -0.8844200697]])
    P_pub = np.array([[2.1801257223, 1.1838415463], [1.1838415463, 2.7688401395]])
    assert np.max(np.abs(res.K - K_pub)) < 1e-9
    assert np.max(np.abs(res.P - P_pub)) < 1e-9
    ev = np.sort_complex(res.closed_loop_eigenvalues)
    assert np.allclose(ev, [0.3384154927 - 0.1829627977j, 0.3384154927 + 0.1829627977j], atol=1e-9)
    K, P = res  # unpacks like a tuple
    assert np.allclose(P, trackmpc.solve_dare(A, B, np.eye(2), np.eye(2)))
    assert np.max(np.abs(np.linalg.eigvals(A + B @ K))) < 1


def test_linear_model_and_errors():
    m = trackmpc.LinearModel(A, B, C)
    assert (m.n, m.m, m.p) == (2, 2, 1)
    assert m.D.shape == (1, 2)
    with pytest.raises(trackmpc.InvalidArgument, match="B: expected a 2xm matrix with 2 rows, got 3x1"):
        trackmpc.LinearModel(A, np.ones((3, 1)), C)
    with pytest.raises(ValueError):
        trackmpc.lqr(A, B, -np.eye(2), np.eye(2))
    with pytest.raises(trackmpc.InvalidArgument, match=r"\(A, B\)"):
        trackmpc.lqr(np.diag([0.5, 2.0]), np.array([[1.0], [0.0]]), np.eye(2), np.eye(1))


def test_zoh_lyapunov_structure():
    Ad, Bd = trackmpc.discretize_zoh(np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]]), 0.2)
    assert np.allclose(Ad, [[1, 0.2], [0, 1]], atol=1e-14)
    assert np.allclose(Bd, [[0.02], [0.2]], atol=1e-14)
    m = trackmpc.LinearModel.from_continuous(np.zeros((1, 1)), np.ones((1, 1)), np.ones((1, 1)), sample_time=0.5)
    assert abs(m.B[0, 0] - 0.5) < 1e-15
    As = np.array([[0.5, 0.2], [-0.1, 0.3]])
    Q = np.eye(2)
    P = trackmpc.solve_discrete_lyapunov(As, Q)
    assert np.allclose(As.T @ P @ As - P + Q, 0, atol=1e-13)
    assert trackmpc.is_schur(As) and not trackmpc.is_schur(A)
    assert trackmpc.steady_state_rank(A, B, C) == 3
    assert trackmpc.every_output_reachable(A, B, C)
    assert trackmpc.is_stabilizable(A, B) and trackmpc.is_controllable(A, B)
    assert trackmpc.is_detectable(A, C) and not trackmpc.is_detectable(A, np.array([[0.0, 1.0]]))
