"""Time-optimal jerk-limited motion between arbitrary states from Python."""
import numpy as np
import pytest

import trackmpc as tm


def test_axis_minimum_time_blocked_intervals_and_fixed_duration():
    lim = tm.StateLimits(v_max=2.0, a_max=3.0, j_max=5.0, v_min=-1.5)
    assert lim.v_min == -1.5 and tm.StateLimits(1, 1, 1).v_min == -1
    ax = tm.StateAxis()
    # Rest to rest: the closed form of JerkLimitedAxis, no blocked interval.
    assert ax.plan(tm.KinematicState(0), tm.KinematicState(4), tm.StateLimits(2, 3, 5)) == tm.Status.Ok
    closed = tm.JerkLimitedTrajectory()
    closed.plan([0, 0, 0], [4, 0, 0], tm.JerkLimits(2, 3, 5))
    assert ax.minimum_duration == pytest.approx(closed.duration, rel=1e-12)
    assert ax.blocked_intervals == []
    # Moving fast towards a target just ahead that must be passed at speed: a blocked interval
    # (the axis either arrives directly or turns around) appears for some states; search a few.
    rng = np.random.default_rng(3)
    found = False
    for _ in range(2000):
        s0 = tm.KinematicState(rng.uniform(-1, 1), rng.uniform(-1.5, 2.0), 0.0)
        s1 = tm.KinematicState(rng.uniform(-1, 1), rng.uniform(-1.5, 2.0), 0.0)
        assert ax.plan(s0, s1, lim) == tm.Status.Ok
        if ax.blocked_intervals:
            found = True
            break
    assert found
    begin, end = ax.blocked_intervals[0]
    assert ax.minimum_duration <= begin < end
    assert not ax.duration_feasible(0.5 * (begin + end))
    assert ax.plan_duration(0.5 * (begin + end)) == tm.Status.InvalidInput
    assert ax.verdict == tm.JerkVerdict.DurationBlocked
    assert ax.plan_duration(end * 1.1) == tm.Status.Ok
    assert ax.duration == pytest.approx(end * 1.1, rel=1e-9)
    assert sum(ax.phase_durations) == pytest.approx(end * 1.1, rel=1e-9)
    t = np.linspace(0, ax.duration, 2001)
    s = ax.sample(t)
    assert s.shape == (2001, 4)
    assert s[:, 1].max() <= 2.0 + 1e-9 and s[:, 1].min() >= -1.5 - 1e-9
    assert np.abs(s[:, 2]).max() <= 3.0 + 1e-9 and np.abs(s[:, 3]).max() <= 5.0 + 1e-12
    np.testing.assert_allclose(s[-1, :3], [s1.p, s1.v, s1.a], atol=1e-8)


def test_trajectory_synchronised_within_limits():
    lims = [tm.StateLimits(5, 10, 50), tm.StateLimits(2, 3, 7, v_min=-1), tm.StateLimits(1, 20, 100)]
    traj = tm.StateTrajectory()
    p0, v0, a0 = [0, 0, 0], [1.0, -0.5, 0.2], [2.0, 1.0, -3.0]
    p1, v1, a1 = [3, -2, 1], [0.0, 0.5, -0.2], [0.0, -1.0, 0.0]
    assert traj.plan(p0, v0, a0, p1, v1, a1, lims) == tm.Status.Ok
    assert traj.verdict == tm.JerkVerdict.Ok
    t = np.linspace(0, traj.duration, 4001)
    s = traj.sample(t)
    for k, lim in enumerate(lims):
        assert traj.axis(k).duration == pytest.approx(traj.duration, rel=1e-9)
        assert traj.axis(k).minimum_duration <= traj.duration
        assert s["velocity"][:, k].max() <= lim.v_max + 1e-9
        assert s["velocity"][:, k].min() >= lim.v_min - 1e-9
        assert np.abs(s["acceleration"][:, k]).max() <= lim.a_max + 1e-9
    np.testing.assert_allclose(s["position"][-1], p1, atol=1e-8)
    np.testing.assert_allclose(s["velocity"][-1], v1, atol=1e-8)
    np.testing.assert_allclose(s["acceleration"][-1], a1, atol=1e-8)
    # Each axis on its own: the longest lasts the synchronised duration when nothing is blocked.
    free = tm.StateTrajectory()
    assert free.plan(p0, v0, a0, p1, v1, a1, lims, tm.Synchronization.None_) == tm.Status.Ok
    assert max(free.axis(k).duration for k in range(3)) == pytest.approx(free.duration)


def test_phase_synchronisation_is_a_straight_line():
    d = np.array([1.0, -0.5, 0.25])
    traj = tm.StateTrajectory()
    lim = tm.StateLimits(2, 3, 5)
    assert traj.plan(0 * d, 0.8 * d, -0.4 * d, 3 * d, 0.2 * d, 0.1 * d, lim,
                     tm.Synchronization.Phase) == tm.Status.Ok
    assert traj.phase_synchronized
    s = traj.sample(np.linspace(0, traj.duration, 501))
    np.testing.assert_allclose(np.outer(s["position"][:, 0], d), s["position"], atol=1e-12)


def test_bad_input_and_verdicts():
    traj = tm.StateTrajectory()
    with pytest.raises(ValueError, match="not planned"):
        traj.sample(np.zeros(2))
    lim = tm.StateLimits(1, 1, 1)
    z = [0, 0, 0]
    assert traj.plan(z, z, z, [1, np.nan, 0], z, z, lim) == tm.Status.InvalidInput
    assert traj.verdict == tm.JerkVerdict.InvalidInput and traj.failed_axis == 1
    # A start that must pass v_max is braked first; without jerk it cannot be.
    assert traj.plan(z, [0.9, 0, 0], [0.5, 0, 0], [1, 1, 1], z, z, lim) == tm.Status.Ok
    assert traj.axis(0).brake_duration > 0 and traj.axis(1).brake_duration == 0
    frozen = tm.StateLimits(1, 1, 0.0)
    assert traj.plan(z, z, [1.5, 0, 0], [1, 0, 0], z, z, frozen) == tm.Status.InvalidInput
    assert traj.verdict == tm.JerkVerdict.StartOutsideLimits and traj.failed_axis == 0
    assert traj.plan(z, z, z, [1, 0, 0], z, z, frozen) == tm.Status.PrimalInfeasible
    assert traj.verdict == tm.JerkVerdict.Unreachable
    assert tm.JerkVerdict.Unreachable.text == "target unreachable within the limits"
    ax = tm.StateAxis()
    with pytest.raises(ValueError, match="not planned"):
        ax.sample(np.zeros(1))
    with pytest.raises(IndexError, match="axis"):
        traj.axis(-1)
