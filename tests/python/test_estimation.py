import numpy as np
import pytest

import trackmpc

A = np.array([[1.0, 1.0], [0.0, 1.0]])
B = np.array([[0.0, 0.5], [1.0, 0.5]])
C = np.array([[1.0, 0.0]])


def test_detectability_on_the_seed_example():
    model = trackmpc.LinearModel(A, B, C)
    with pytest.raises(trackmpc.InvalidArgument, match=r"input_disturbance\(model, \{0\}\)"):
        trackmpc.check_detectable(model, trackmpc.output_disturbance(model))
    trackmpc.check_detectable(model, trackmpc.input_disturbance(model, [0]))


def test_estimator_converges_to_constant_input_disturbance():
    model = trackmpc.LinearModel(A, B, C)
    est = trackmpc.OffsetFreeEstimator(model, trackmpc.input_disturbance(model, [0]))
    rng = np.random.default_rng(0)
    x = np.array([0.5, -0.2])
    d = 0.05
    u = np.zeros(2)
    for _ in range(300):
        assert est.update(u, C @ x) == trackmpc.Status.Ok
        x_now = x.copy()
        u = 0.1 * rng.uniform(-1, 1, 2)
        x = A @ x + B @ (u + np.array([d, 0.0]))
    assert abs(est.d_hat[0] - d) < 1e-8
    assert np.max(np.abs(est.x_hat - x_now)) < 1e-8
    assert est.update(u, np.array([np.nan])) == trackmpc.Status.InvalidInput
    pp = trackmpc.OffsetFreeEstimator(model, trackmpc.input_disturbance(model, [0]),
                                      np.array([0.5, 0.4, 0.3], dtype=complex))
    assert np.allclose(np.sort(pp.error_eigenvalues.real), [0.3, 0.4, 0.5], atol=1e-9)
