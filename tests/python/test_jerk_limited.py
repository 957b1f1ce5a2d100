"""Time-optimal jerk-limited rest-to-rest motion from Python."""
import numpy as np
import pytest

import trackmpc as tm


def test_closed_form_cases():
    lim = tm.JerkLimits(v_max=5.0, a_max=10.0, j_max=50.0)
    traj = tm.JerkLimitedTrajectory()
    # Long move on x: cruise at v_max. Minimum time = D/V + V/A + A/J (trapezoid with jerk ramps).
    assert traj.plan([0, 0, 0], [20, 0.1, 0], lim) == tm.Status.Ok
    assert traj.limiting_axis == 0
    assert traj.duration == pytest.approx(20 / 5 + 5 / 10 + 10 / 50, rel=1e-12)
    assert traj.axis(0).reaches_velocity_limit and traj.axis(0).reaches_acceleration_limit
    # Tiny move: pure jerk, T = 4 (D / 2J)^(1/3).
    assert traj.plan([0, 0, 0], [0, 0, 1e-3], lim) == tm.Status.Ok
    assert traj.duration == pytest.approx(4 * (1e-3 / 100) ** (1 / 3), rel=1e-12)
    assert not traj.axis(2).reaches_acceleration_limit


def test_sampled_motion_within_limits_and_synchronised():
    lims = [tm.JerkLimits(5, 10, 50), tm.JerkLimits(2, 3, 7), tm.JerkLimits(1, 20, 100)]
    traj = tm.JerkLimitedTrajectory()
    assert traj.plan([0, 0, 0], [3, -2, 1], lims) == tm.Status.Ok
    t = np.linspace(0, traj.duration, 4001)
    s = traj.sample(t)
    for k, lim in enumerate(lims):
        assert np.abs(s["velocity"][:, k]).max() <= lim.v_max * (1 + 1e-9)
        assert np.abs(s["acceleration"][:, k]).max() <= lim.a_max * (1 + 1e-9)
        assert traj.axis(k).duration == traj.duration
    # The velocity integrates to the position (trapezoid rule on the fine grid).
    dp = np.trapz(s["velocity"], t, axis=0)
    np.testing.assert_allclose(dp, [3, -2, 1], atol=1e-5)
    np.testing.assert_allclose(s["position"][-1], [3, -2, 1], atol=1e-12)


def test_bad_input():
    traj = tm.JerkLimitedTrajectory()
    with pytest.raises(ValueError, match="not planned"):
        traj.sample(np.zeros(2))
    assert traj.plan([0, 0, 0], [1, 1, 1], tm.JerkLimits(0.0, 1, 1)) == tm.Status.InvalidInput
    assert traj.plan([np.nan, 0, 0], [1, 1, 1], tm.JerkLimits(1, 1, 1)) == tm.Status.InvalidInput
    assert not traj.valid
    with pytest.raises(IndexError, match="axis"):
        traj.axis(3)
