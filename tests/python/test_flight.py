"""The multicopter flight stack from Python: the loop is stepped from Python, every step runs
in C++ (estimator, outer controller, inner loop, vehicle)."""
import numpy as np
import pytest

import trackmpc as tm


def _pid_stack():
    s = tm.FlightControllerSettings()
    s.kind = tm.FlightControllerKind.Pid
    return tm.make_flight_stack(tm.Airframe.quadrotor_1kg(), s)


def test_pid_flies_the_figure_eight_stepped_from_python():
    air = tm.Airframe.quadrotor_1kg()
    stack = _pid_stack()
    assert stack.controller_name == "position_pid"
    plan, duration = tm.figure_eight_reference(stack)
    assert 4.0 < duration < 20.0
    fs = tm.FlightSettings()
    fs.duration = duration + 2.0
    fs.start = np.array([0.0, 0.0, 1.5])
    f = tm.Flight(air, stack, plan, fs)
    steps = 0
    while f.step() == tm.Status.Working:
        steps += 1
    assert steps + 1 == f.steps == f.trace.size
    m = f.metrics()
    assert m["failed_steps"] == 0
    # The PX4-style baseline follows the nominal eight within half a metre (measured 0.20 m).
    assert 0.0 < m["max_position_error"] < 0.5
    x = np.asarray(f.trace.x)
    assert x.shape == (f.steps, 9) and np.all(np.isfinite(x))
    assert f.true_disturbance.shape == (f.steps, 3)


def test_mass_error_shows_in_the_true_disturbance():
    air = tm.Airframe.quadrotor_1kg()
    stack = _pid_stack()
    plan = tm.Reference.constant(np.array([0.0, 0.0, 1.0, 0, 0, 0, 0, 0, 0]))
    fs = tm.FlightSettings()
    fs.duration = 3.0
    fs.start = np.array([0.0, 0.0, 1.0])
    fs.mass_scale = 1.25
    f = tm.Flight(air, stack, plan, fs)
    f.run()
    d = f.true_disturbance
    # 25 % heavier: a commanded a lifts (a + g)/1.25 − g, so hovering needs a = 0.25 g and the
    # outer model's disturbance is d = p̈ − a = −0.25 g.
    assert d[-1, 2] == pytest.approx(-0.25 * 9.81, abs=0.03)


def test_bad_flight_settings_are_rejected():
    air = tm.Airframe.quadrotor_1kg()
    s = tm.FlightControllerSettings()
    s.kind = tm.FlightControllerKind.Pid
    s.translational.tilt_max = 1.3
    with pytest.raises(tm.InvalidArgument, match="tilt_max"):
        tm.make_flight_stack(air, s)
    fs = tm.FlightSettings()
    fs.duration = 0.0
    plan = tm.Reference.constant(np.zeros(9))
    with pytest.raises(tm.InvalidArgument, match="duration"):
        tm.Flight(air, _pid_stack(), plan, fs)


def test_terminal_ingredients_are_set_from_python():
    # The defaults (docs/flight.md "Terminal ingredients") and the terminal equality, which
    # needs no Γ (set-up in milliseconds): a wind hover stays offset-free and feasible.
    s = tm.FlightControllerSettings()
    assert s.terminal == tm.TerminalKind.InvariantSet
    assert s.lam == pytest.approx(0.7)
    assert s.translational.terminal_cone_facets == 6
    assert s.qp_coordinates == tm.QpCoordinates.Auto
    assert np.all(np.asarray(s.terminal_state_weight) == 0.0) and s.terminal_input_weight == 0.0
    s.terminal = tm.TerminalKind.Equality
    air = tm.Airframe.quadrotor_1kg()
    stack = tm.make_flight_stack(air, s)
    plan = tm.Reference.constant(np.array([0.0, 0.0, 1.0, 0, 0, 0, 0, 0, 0]))
    fs = tm.FlightSettings()
    fs.duration = 10.0
    fs.start = np.array([0.0, 0.0, 1.0])
    fs.wind_mean = np.array([3.0, 0.0, 0.0])
    f = tm.Flight(air, stack, plan, fs)
    f.run()
    m = f.metrics()
    assert m["failed_steps"] == 0
    assert m["final_position_error"] < 1e-4
    # A terminal state weight without its input weight is rejected, naming the field.
    s = tm.FlightControllerSettings()
    s.terminal_state_weight = np.array([1000.0, 10.0, 0.1])
    with pytest.raises(tm.InvalidArgument, match="terminal_input_weight"):
        tm.make_flight_stack(air, s)
