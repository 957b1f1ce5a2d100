"""Python bindings of flatness, piecewise polynomials, waypoint solves and time allocation."""
import json
import math
import os
import pathlib
import subprocess

import numpy as np
import pytest

import trackmpc


def shared_dir():
    src = pathlib.Path(os.environ.get("TRACKMPC_SOURCE_DIR", pathlib.Path(__file__).parents[2]))
    for cand in (src.parent / "shared", src.parent.parent / "shared"):
        if (cand / "bench" / "traj").is_dir():
            return cand
    pytest.skip("shared benchmark data not found")


def read_bench(K):
    w, T = [], []
    for line in (shared_dir() / "bench" / "traj" / f"waypoints_K{K}.csv").read_text().splitlines():
        if not line or line.startswith("#"):
            continue
        parts = line.split(",")
        if parts[0] == "w":
            w.append([float(x) for x in parts[2:5]])
        elif parts[0] == "T":
            T.append(float(parts[2]))
    return np.array(w), np.array(T)


def test_g11_single_segment():
    solver = trackmpc.WaypointSolver(3, 1)
    status = solver.solve(np.array([[0.0, 0, 0], [1.0, 0, 0]]), np.array([1.0]))
    assert status == trackmpc.Status.Ok
    c = solver.trajectory.coefficients
    np.testing.assert_allclose(c[:, 0], [0, 0, 0, 10, -15, 6], atol=1e-12)
    assert solver.energy() == pytest.approx(720.0, rel=1e-12)
    snap = trackmpc.minimum_derivative_trajectory_1d(np.array([0.0, 1.0]), np.array([1.0]), 4)
    np.testing.assert_allclose(snap.coefficients[4:], [35, -84, 70, -20], atol=1e-10)
    assert snap.energy(4) == pytest.approx(100800.0, rel=1e-12)


@pytest.mark.parametrize("s,expected", [(3, 1575.7295888), (4, 27137.8934523)])
def test_bench_energy_k10(s, expected):
    w, T = read_bench(10)
    pp = trackmpc.minimum_derivative_trajectory(w, T, s)
    assert pp.num_segments == 9 and pp.degree == 2 * s - 1
    assert pp.energy(s) == pytest.approx(expected, rel=1e-9)
    np.testing.assert_allclose(pp.evaluate(pp.start_time(4)), w[4], atol=1e-9)
    ts = np.linspace(0, pp.total_duration, 7)
    assert pp.evaluate_many(ts, 1).shape == (7, 3)


def test_adjoint_gradient_matches_finite_differences():
    w, T = read_bench(10)
    solver = trackmpc.WaypointSolver(4, 9)
    assert solver.solve(w, T) == trackmpc.Status.Ok
    gT, gq = solver.gradient()
    assert gq.shape == (10, 3)
    h = 1e-5
    for i in (0, 4, 8):
        Tp, Tm = T.copy(), T.copy()
        Tp[i] += h
        Tm[i] -= h
        solver.solve(w, Tp)
        Jp = solver.energy()
        solver.solve(w, Tm)
        Jm = solver.energy()
        assert gT[i] == pytest.approx((Jp - Jm) / (2 * h), rel=1e-5)


def test_flatness_hover_and_singular():
    v = trackmpc.Vehicle()
    st = trackmpc.flat_state(trackmpc.FlatOutput(yaw=0.3, yaw_rate=0.5), v)
    assert st.status == trackmpc.Status.Ok
    assert st.thrust == pytest.approx(9.81)
    assert st.body_rates[2] == pytest.approx(0.5)
    np.testing.assert_allclose(st.rotation @ st.rotation.T, np.eye(3), atol=1e-12)
    fall = trackmpc.flat_state(trackmpc.FlatOutput(acceleration=np.array([0, 0, -9.81])), v)
    assert fall.status == trackmpc.Status.Singular
    assert np.all(np.isfinite(fall.body_rates))
    tilted = trackmpc.FlatOutput(acceleration=np.array([3.0, 1.0, 0.0]), jerk=np.array([1.0, 2, 0]),
                                 yaw=0.4, yaw_rate=1.0)
    exact = trackmpc.flat_state(tilted, v).body_rates[2]
    assert abs(trackmpc.simplified_yaw_rate(tilted, v) - exact) > 1e-3


def test_time_allocation_and_scaling():
    w, T = read_bench(10)
    settings = trackmpc.TimeAllocationSettings()
    settings.time_weight = 100.0
    alloc = trackmpc.TimeAllocator(4, 9, settings)
    K, g = alloc.objective(w, T)
    h = 1e-5
    Tp = T.copy()
    Tp[3] += h
    Kp, _ = alloc.objective(w, Tp)
    assert g[3] == pytest.approx((Kp - K) / h, rel=1e-3)
    res = alloc.optimize(w, T)
    assert res.status == trackmpc.Status.Optimal
    assert res.objective < res.initial_objective
    assert np.all(alloc.durations > 0)
    pos = alloc.trajectory
    traj = trackmpc.FlatTrajectory(pos, trackmpc.heading_yaw(pos, 4))
    vehicle = trackmpc.Vehicle()
    vehicle.omega_max = 2.0
    out = trackmpc.scale_to_limits(traj, vehicle)
    assert out.status == trackmpc.Status.Ok and out.report.feasible
    rep = trackmpc.check_limits(traj, vehicle, 200)
    assert rep.max_thrust <= vehicle.f_max * 1.01 and rep.max_tilt_rate <= vehicle.omega_max * 1.01
    samples = traj.sample(50.0, vehicle)
    assert samples["position"].shape[1] == 3
    assert samples["time"][-1] == pytest.approx(traj.total_duration)
    assert np.all(samples["thrust"] <= vehicle.f_max * 1.01)


def test_collision_checks():
    pp = trackmpc.minimum_derivative_trajectory(np.array([[0.0, 0, 1], [2.0, 0, 1]]),
                                                np.array([2.0]), 3)
    assert trackmpc.check_half_space(pp, np.array([0, 0, -1.0]), -0.5).free  # z >= 0.5
    hit = trackmpc.check_outside_box(pp, np.array([0.9, -1, 0]), np.array([1.1, 1, 2]))
    assert hit.violation_found and not hit.free
    assert 0.0 < hit.time < 2.0
    assert trackmpc.check_inside_box(pp, np.array([-1, -1, 0.0]), np.array([3, 1, 2.0])).free
    assert trackmpc.check_half_space(pp, trackmpc.floor_plane(0.5)).free
    box = trackmpc.Box()
    box.lower = np.array([0.9, -1, 0])
    box.upper = np.array([1.1, 1, 2])
    assert trackmpc.check_outside_box(pp, box).violation_found


def test_bad_input_raises_clear_errors():
    with pytest.raises(trackmpc.InvalidArgument, match="at least 2 waypoints"):
        trackmpc.minimum_derivative_trajectory(np.zeros((1, 3)), np.zeros(0), 3)
    with pytest.raises(trackmpc.InvalidArgument, match="durations"):
        trackmpc.minimum_derivative_trajectory(np.zeros((2, 3)), np.array([-1.0]), 3)
    w = np.zeros((3, 3))
    w[1, 1] = np.nan
    with pytest.raises(trackmpc.InvalidArgument, match="finite"):
        trackmpc.minimum_derivative_trajectory(w, np.ones(2), 3)
    with pytest.raises(trackmpc.InvalidArgument, match="order"):
        trackmpc.WaypointSolver(0, 3)
    with pytest.raises(trackmpc.InvalidArgument):
        trackmpc.WaypointSolver(3, 2).solve(np.zeros((3, 2)), np.ones(2))
    assert trackmpc.WaypointSolver(3, 2).solve(np.zeros((3, 3)), np.array([1.0, 0.0])) == \
        trackmpc.Status.InvalidInput


def test_demo_and_figures(tmp_path):
    """`trackmpc demo --only waypoints` runs examples/plan_courtyard.yaml as `trackmpc run`
    does: time allocation, scaling to the limits, the samples within them; then its figures."""
    build = pathlib.Path(os.environ.get("TRACKMPC_BUILD_DIR", ""))
    exe = build / "bin" / "trackmpc"
    if not exe.exists():
        pytest.skip("trackmpc CLI not built")
    subprocess.run([str(exe), "demo", "--only", "waypoints", "--out", str(tmp_path)], check=True,
                   capture_output=True)
    result = tmp_path / "waypoints"
    summary = json.loads((result / "summary.json").read_text())
    assert summary["kind"] == "plan" and summary["feasible"] is True
    assert summary["allocation"]["status"] == "optimal"
    assert summary["allocation"]["objective"] < summary["allocation"]["initial_objective"]
    assert summary["scaling"]["feasible"] and summary["scaling"]["factor"] < 1
    assert summary["sampled"]["thrust_max"] <= summary["vehicle"]["f_max"] * 1.01
    assert summary["sampled"]["rate_max"] <= summary["vehicle"]["omega_max"] * 1.01
    # The scaled trajectory's durations are the allocated ones times the factor.
    k = summary["scaling"]["factor"]
    np.testing.assert_allclose(summary["durations"],
                               k * np.asarray(summary["allocation"]["durations"]), rtol=1e-9)
    from trackmpc import plot
    written = plot.plot_plan(result, summary)
    assert written and all(pathlib.Path(p).stat().st_size > 1000 for p in written)


def test_unsolved_raises_not_zero():
    # Issue 16: before solve() the trajectory and energy were zeros (then NaN in C++, which
    # Python turns into an error naming what is missing).
    solver = trackmpc.WaypointSolver(3, 2)
    assert not solver.solved
    with pytest.raises(trackmpc.Error, match="solve"):
        solver.energy()
    with pytest.raises(trackmpc.Error, match="solve"):
        solver.trajectory
    with pytest.raises(trackmpc.Error, match="generate"):
        trackmpc.MotionPrimitive().position(0.5)
    q = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0]])
    assert solver.solve(q, np.ones(2)) == trackmpc.Status.Ok
    assert solver.solved and np.isfinite(solver.energy())
