"""Python bindings of the sim layer: plants, ClosedLoop settings and the Trace."""
import numpy as np
import pytest

import trackmpc as t

A = np.array([[1.0, 1.0], [0.0, 1.0]])
B = np.array([[0.0, 0.5], [1.0, 0.5]])
C = np.array([[1.0, 0.0]])


def di():
    return t.LinearModel(A, B, C)


def test_lti_plant_dynamics_and_disturbance():
    plant = t.LtiPlant(di(), np.array([1.0, -0.5]))
    assert isinstance(plant, t.Plant) and (plant.nx, plant.nu, plant.ny) == (2, 2, 1)
    plant.add_disturbance(t.DisturbanceSignal.step(np.array([0.2]), 1), B[:, :1])
    u = np.array([0.1, -0.2])
    x = plant.state()
    plant.step(u)  # k = 0: the step acts from k = 1
    x = A @ x + B @ u
    np.testing.assert_allclose(plant.state(), x, atol=1e-15)
    plant.step(u)
    x = A @ x + B @ u + B[:, 0] * 0.2
    np.testing.assert_allclose(plant.state(), x, atol=1e-15)
    np.testing.assert_allclose(plant.output(), C @ x, atol=1e-15)
    assert plant.sample == 2
    plant.reset(np.zeros(2))
    assert plant.sample == 0 and np.all(plant.state() == 0)
    with pytest.raises(t.Error):
        plant.step(np.zeros(3))


def test_noise_is_seeded():
    def run(seed):
        p = t.LtiPlant(di())
        p.set_measurement_noise(np.array([0.1]), seed)
        p.set_process_noise(np.array([0.01, 0.02]), seed + 1)
        out = []
        for _ in range(5):
            out.append(p.output()[0])
            p.step(np.zeros(2))
        return np.array(out), p.state()

    a, xa = run(3)
    b, xb = run(3)
    c, _ = run(4)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(xa, xb)
    assert np.any(a != c) and np.any(xa != 0.0)


def test_disturbance_signal():
    s = t.DisturbanceSignal(np.array([1.0]), np.array([0.5]), start=2)
    assert s.at(1)[0] == 0.0 and s.at(2)[0] == 1.0 and s.at(4)[0] == 2.0
    assert t.DisturbanceSignal.constant(np.array([3.0])).at(0)[0] == 3.0


def test_closed_loop_settings_and_operating_point():
    s = t.ClosedLoopSettings(steps=5, sample_time=0.5)
    assert s.steps == 5 and s.sample_time == 0.5 and s.preview == -1
    # The plant runs around an operating point: the controller sees deviations only.
    x_op = np.array([1.0, 0.0])  # a steady state of the double integrator with u = 0
    plant = t.LtiPlant(di(), x_op + np.array([0.5, 0.0]))
    ctl = t.TargetLqr(di(), t.Constraints.symmetric_box(2, 5.0, 2, 0.3))
    loop = t.ClosedLoop(plant, ctl, t.Reference.constant(0.0),
                        t.ClosedLoopSettings(steps=80, sample_time=0.5, x_op=x_op,
                                             y_op=np.array([1.0])))
    tr = loop.run()
    np.testing.assert_allclose(tr.x[0], [0.5, 0.0])  # deviation variables in the trace
    np.testing.assert_allclose(tr.time[:3], [0.0, 0.5, 1.0])
    np.testing.assert_allclose(tr.x_end, [0.0, 0.0], atol=1e-6)
    np.testing.assert_allclose(plant.state(), x_op, atol=1e-6)
    assert tr.capacity == 80 and tr.nx_hat == 0 and tr.nd == 0
    assert tr.solve_time_max_us() >= tr.solve_time_median_us() >= 0.0
    with pytest.raises(t.Error, match="x_op"):
        t.ClosedLoop(plant, ctl, t.Reference.constant(0.0),
                     t.ClosedLoopSettings(steps=3, x_op=np.zeros(3)))


def test_trace_csv_of_a_closed_loop():
    plant = t.LtiPlant(di(), np.array([0.5, 0.0]))
    ctl = t.MpcForTracking(di(), t.Constraints.symmetric_box(2, 5.0, 2, 0.3))
    tr = t.ClosedLoop(plant, ctl, t.Reference.constant(1.0), t.ClosedLoopSettings(steps=4)).run()
    text = t.trace_csv(tr)
    lines = text.strip().splitlines()
    assert len(lines) == 5  # header + 4 samples


def test_cstr_plant_holds_its_steady_state():
    plant = t.CstrPlant()
    assert (plant.nx, plant.nu, plant.ny) == (3, 2, 3)
    x0 = plant.state()
    assert 0.8 < x0[0] < 0.95 and 320 < x0[1] < 330
    u_ss = np.array([300.0, 0.1])
    for _ in range(5):
        plant.step(u_ss)
    np.testing.assert_allclose(plant.state(), x0, rtol=1e-6)
    assert plant.inlet_flow(3) == pytest.approx(0.1)
