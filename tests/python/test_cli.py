"""The trackmpc command line on the examples: exit codes, messages, outputs."""
import json
import math
import os
import pathlib
import subprocess

import pytest

SOURCE = pathlib.Path(os.environ.get("TRACKMPC_SOURCE_DIR", pathlib.Path(__file__).parents[2]))
BUILD = pathlib.Path(os.environ.get("TRACKMPC_BUILD_DIR", SOURCE / "build"))
CLI = BUILD / "bin" / "trackmpc"
EXAMPLES = sorted((SOURCE / "examples").glob("*.yaml"))
FLIGHTS = [p for p in EXAMPLES if "\nkind: flight\n" in "\n" + p.read_text()]
SCENARIOS = [p for p in EXAMPLES if not p.name.startswith("plan_") and p not in FLIGHTS]
PLANS = [p for p in EXAMPLES if p.name.startswith("plan_")]

pytestmark = pytest.mark.skipif(not CLI.exists(), reason="trackmpc binary not built")


def trackmpc(*args, cwd=None):
    return subprocess.run([str(CLI), *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, timeout=300)


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_check_every_example(path):
    res = trackmpc("check", path)
    assert res.returncode == 0, res.stderr
    assert "ok: " in res.stdout


def test_check_describes_the_controller():
    res = trackmpc("check", SOURCE / "examples" / "fig2_mpc_for_tracking.yaml")
    assert "mpc_for_tracking, N = 3" in res.stdout
    assert "nx = 2, nu = 2, ny = 1" in res.stdout


def test_bad_file_exit_code_and_location(tmp_path):
    text = (SOURCE / "examples" / "fig2_mpc_for_tracking.yaml").read_text()
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace("  N: 3\n", "  N: 3\n  horizon: 4\n"))
    res = trackmpc("check", bad)
    assert res.returncode == 3
    line = next(i for i, l in enumerate(bad.read_text().splitlines(), 1) if "horizon" in l)
    assert f"bad.yaml:{line}:3: controller.horizon: unknown key" in res.stderr
    res = trackmpc("check", tmp_path / "missing.yaml")
    assert res.returncode == 3
    assert "cannot open" in res.stderr


def test_usage_errors_exit_2():
    assert trackmpc().returncode == 2
    assert trackmpc("check").returncode == 2
    assert trackmpc("frobnicate").returncode == 2
    assert trackmpc("demo", "--only", "no_such_demo").returncode == 2


def test_help_has_examples_and_exit_codes():
    res = trackmpc("--help")
    assert res.returncode == 0
    assert "Exit codes" in res.stdout
    res = trackmpc("check", "--help")
    assert res.returncode == 0 and "Example" in res.stdout


def _synthetic_closed_loop(result_dir):
    result_dir.mkdir(parents=True)
    lines = ["t,x1,x2,u1,u2,y1,r1,ra1,status,cost,solve_time_us"]
    for k in range(10):
        lines.append(f"{k},{1 - 0.1 * k},{-0.1},{0.1},{-0.1},{1 - 0.1 * k},0.5,0.7,optimal,1,3")
    (result_dir / "trace.csv").write_text("\n".join(lines) + "\n")
    summary = {"kind": "closed_loop", "name": "synthetic", "trace": "trace.csv",
               "scenario": {"constraints": {"x": {"min": [-5, -5], "max": [5, 5]},
                                            "u": {"min": [-0.3, -0.3], "max": [0.3, None]}}}}
    (result_dir / "summary.json").write_text(json.dumps(summary))


def test_plot_module_draws_closed_loop_and_reports_unknown_kinds(tmp_path):
    import sys
    _synthetic_closed_loop(tmp_path / "a" / "run")
    env = dict(os.environ, MPLBACKEND="Agg")
    res = subprocess.run([sys.executable, "-m", "trackmpc.plot", str(tmp_path)],
                         capture_output=True, text=True, env=env, timeout=300)
    assert res.returncode == 0, res.stderr
    for stem in ("outputs", "inputs", "phase"):
        for ext in ("png", "svg"):
            path = tmp_path / "a" / "run" / f"{stem}.{ext}"
            assert path.exists() and path.stat().st_size > 1000
    (tmp_path / "b").mkdir()
    (tmp_path / "b" / "summary.json").write_text(json.dumps({"kind": "no_such_kind"}))
    res = subprocess.run([sys.executable, "-m", "trackmpc.plot", str(tmp_path)],
                         capture_output=True, text=True, env=env, timeout=300)
    assert res.returncode == 1
    assert "no figure maker for kind 'no_such_kind'" in res.stderr
    res = subprocess.run([sys.executable, "-m", "trackmpc.plot", str(tmp_path / "none")],
                         capture_output=True, text=True, env=env, timeout=300)
    assert res.returncode == 2


def _read_terminal(leader):
    """Everything written to a pty until the process holding its other end ends."""
    seen = b""
    while True:
        try:
            chunk = os.read(leader, 4096)
        except OSError:  # the terminal closes when the process ends
            break
        if not chunk:
            break
        seen += chunk
    return seen


def test_plot_shows_a_bar_only_on_a_terminal(tmp_path):
    """Issue 16: the plotter was silent while it drew (a minute for a whole out/). On a terminal
    stderr shows a bar; the written paths still go to stdout; nothing of it on a pipe."""
    import pty
    import sys
    _synthetic_closed_loop(tmp_path / "a" / "run")
    _synthetic_closed_loop(tmp_path / "b" / "run")
    env = dict(os.environ, MPLBACKEND="Agg")
    leader, follower = pty.openpty()
    proc = subprocess.Popen([sys.executable, "-m", "trackmpc.plot", str(tmp_path)],
                            stdout=subprocess.PIPE, stderr=follower, env=env)
    os.close(follower)
    seen = _read_terminal(leader)
    stdout = proc.stdout.read().decode()
    assert proc.wait(timeout=300) == 0
    proc.stdout.close()
    os.close(leader)
    assert "plotting" in seen.decode(errors="replace") and "2/2" in seen.decode(errors="replace")
    assert stdout.count("outputs.png") == 2
    res = subprocess.run([sys.executable, "-m", "trackmpc.plot", str(tmp_path)],
                         capture_output=True, text=True, env=env, timeout=300)
    assert res.returncode == 0 and res.stderr == "", res.stderr
    assert res.stdout.count("outputs.png") == 2


def test_plot_sets_kind(tmp_path):
    from trackmpc import plot
    summary = {"kind": "sets", "name": "s", "coordinates": ["x1", "x2"],
               "sets": [{"name": "a", "label": "square",
                         "vertices": [[0, 0], [1, 0], [1, 1], [0, 1]]}],
               "points": [{"label": "x0", "x": [0.5, 0.5]}]}
    paths = plot.plot_sets(tmp_path, summary)
    assert sorted(p.suffix for p in paths) == [".png", ".svg"]


@pytest.mark.parametrize("path", PLANS, ids=lambda p: p.name)
def test_plan_every_plan_example(path, tmp_path):
    out = tmp_path / path.stem
    res = trackmpc("plan", path, "--out", out)
    assert res.returncode == 0, res.stdout + res.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["kind"] == "plan" and summary["feasible"] is True
    rows = (out / "trajectory.csv").read_text().splitlines()
    assert rows[0].startswith("t,px,py,pz")
    assert len(rows) > 10
    # No temporary files are left next to the results.
    assert sorted(p.name for p in out.iterdir()) == ["summary.json", "trajectory.csv"]


def test_plan_infeasible_exit_1_and_write_failure_exit_5(tmp_path):
    text = (SOURCE / "examples" / "plan_primitive.yaml").read_text()
    bad = tmp_path / "tight.yaml"
    bad.write_text(text.replace("f_max: 25", "f_max: 12"))
    res = trackmpc("plan", bad, "--out", tmp_path / "tight")
    assert res.returncode == 1, res.stdout + res.stderr
    assert "NOT feasible" in res.stdout
    blocker = tmp_path / "file"
    blocker.write_text("x")
    res = trackmpc("plan", SOURCE / "examples" / "plan_primitive.yaml", "--out", blocker / "sub")
    assert res.returncode == 5, res.stdout + res.stderr


def _check_closed_loop(out, summary):
    assert summary["kind"] == "closed_loop"
    assert summary["expectations_met"] is True
    assert summary["statistics"]["max_constraint_violation"] <= 1e-6
    rows = (out / "trace.csv").read_text().splitlines()
    assert len(rows) == summary["scenario"]["steps"] + 1


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.name)
def test_run_every_scenario(path, tmp_path):
    out = tmp_path / path.stem
    res = trackmpc("run", path, "--out", out)
    assert res.returncode == 0, res.stdout + res.stderr
    summary = json.loads((out / "summary.json").read_text())
    has_sets = "\nsets:\n" in "\n" + path.read_text()
    assert (out / "sets.json").exists() == has_sets
    if summary["kind"] == "comparison":
        # A file with variants: one folder per run, each a closed-loop result.
        assert summary["expectations_met"] is True
        assert [r["dir"] for r in summary["runs"]] == [r["name"] for r in summary["runs"]]
        for run in summary["runs"]:
            sub = json.loads((out / run["dir"] / "summary.json").read_text())
            _check_closed_loop(out / run["dir"], sub)
            assert sub["statistics"] == run["statistics"]
    else:
        _check_closed_loop(out, summary)
        assert summary["statistics"]["failed_steps"] == 0
    assert "\r" not in res.stderr  # no progress bar when stderr is not a terminal


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_run_dispatches_every_example(path, tmp_path):
    """`trackmpc run` takes every example file: scenario, flight or plan (by its kind)."""
    text = path.read_text()
    if path in FLIGHTS and ("kind: mpc_for_tracking" in text or "kind: tracking_mpc" in text):
        pytest.skip("an MPC flight's set-up takes 10-25 s per controller (Γ); checked by "
                    "test_check_every_example, flown by the quadrotor demo")
    out = tmp_path / path.stem
    res = trackmpc("run", path, "--out", out)
    assert res.returncode == 0, res.stdout + res.stderr
    kind = json.loads((out / "summary.json").read_text())["kind"]
    expected = ("plan" if path in PLANS else "flight" if path in FLIGHTS
                else ("closed_loop", "comparison"))
    assert kind in expected


def test_fig1_variants_and_their_figures(tmp_path):
    """The seed's Fig. 1 from one file: the switch to r2 loses feasibility as the file expects
    (exit code 0), the other runs do not; the comparison figures are drawn over the sets."""
    out = tmp_path / "fig1"
    res = trackmpc("run", SOURCE / "examples" / "fig1_tracking_mpc.yaml", "--out", out)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "X_3(4.5): 11 vertices, x0 outside" in res.stdout
    summary = json.loads((out / "summary.json").read_text())
    runs = {r["name"]: r for r in summary["runs"]}
    assert list(runs) == ["to_r1", "switch_to_r2", "redesign_N10"]
    assert runs["to_r1"]["statistics"]["failed_steps"] == 0
    assert runs["switch_to_r2"]["statistics"]["failed_steps"] >= 1
    assert runs["redesign_N10"]["statistics"]["final_tracking_error"] < 1e-6
    rows = (out / "switch_to_r2" / "trace.csv").read_text().splitlines()
    assert rows[11].split(",")[rows[0].split(",").index("status")] == "primal infeasible"
    from trackmpc import plot
    paths = plot.plot_comparison(out, summary)
    assert sorted(p.stem for p in paths) == ["inputs", "inputs", "outputs", "outputs",
                                             "phase", "phase"]
    assert all(p.stat().st_size > 1000 for p in paths)


def test_unmet_expectation_exits_1(tmp_path):
    text = (SOURCE / "examples" / "fig1_tracking_mpc.yaml").read_text()
    bad = tmp_path / "strict.yaml"
    bad.write_text(text.replace("failed_steps: {min: 1}", "failed_steps: {max: 0}"))
    res = trackmpc("run", bad, "--out", tmp_path / "o")
    assert res.returncode == 1, res.stdout + res.stderr
    assert "NOT as expected: failed_steps = 11, expected at most 0" in res.stdout
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert summary["expectations_met"] is False


def test_variant_bad_key_exit_3_at_its_line(tmp_path):
    text = (SOURCE / "examples" / "offset_free.yaml").read_text()
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace("    estimator: {kind: none}\n",
                                "    estimator: {kind: none}\n    horizon: 3\n"))
    line = next(i for i, l in enumerate(bad.read_text().splitlines(), 1) if "horizon" in l)
    for command in ("check", "run"):
        res = trackmpc(command, bad, *(["--out", tmp_path / "o"] if command == "run" else []))
        assert res.returncode == 3, res.stderr
        assert f"bad.yaml:{line}:5: variants[1].horizon: unknown key" in res.stderr


def _without_timing(summary):
    """A summary with the measured solve times (and the file path) left out."""
    if isinstance(summary, dict):
        return {k: _without_timing(v) for k, v in summary.items()
                if not k.startswith("solve_time") and k != "file"}
    if isinstance(summary, list):
        return [_without_timing(v) for v in summary]
    return summary


def _trace_without_timing(path):
    rows = [r.split(",") for r in path.read_text().splitlines()]
    keep = [i for i, name in enumerate(rows[0]) if name != "solve_time_us"]
    return [[r[i] for i in keep] for r in rows]


@pytest.mark.parametrize("demo,example", [("fig1", "fig1_tracking_mpc.yaml"),
                                          ("fig2", "fig2_mpc_for_tracking.yaml"),
                                          ("offset_free_mpc", "offset_free.yaml"),
                                          ("offset_free", "cstr_offset_free.yaml"),
                                          ("periodic", "periodic_tracking.yaml")])
def test_demo_output_is_what_run_writes_for_its_file(demo, example, tmp_path):
    res = trackmpc("demo", "--only", demo, "--out", tmp_path / "demo")
    assert res.returncode == 0, res.stdout + res.stderr
    ran = trackmpc("run", SOURCE / "examples" / example, "--out", tmp_path / "run")
    assert ran.returncode == 0, ran.stdout + ran.stderr
    a, b = tmp_path / "demo" / demo, tmp_path / "run"
    files = sorted(p.relative_to(a) for p in a.rglob("*"))
    assert files == sorted(p.relative_to(b) for p in b.rglob("*"))
    for f in files:
        if f.name == "summary.json":
            assert (_without_timing(json.loads((a / f).read_text()))
                    == _without_timing(json.loads((b / f).read_text()))), f
        elif f.name == "trace.csv":
            assert _trace_without_timing(a / f) == _trace_without_timing(b / f), f
        elif f.suffix:
            assert (a / f).read_text() == (b / f).read_text(), f
    # The demo prints what run prints (the lines about the results, not the folder written).
    printed = [l for l in ran.stdout.splitlines() if not l.startswith("wrote ")]
    for line in printed:
        head = line.split(", solve time")[0]
        assert head in res.stdout, head


def test_demo_list_names_the_files():
    res = trackmpc("demo", "--list")
    assert res.returncode == 0
    lines = {l.split("\t")[0]: l.split("\t") for l in res.stdout.splitlines()}
    assert lines["fig1"][2] == "fig1_tracking_mpc.yaml"
    assert lines["offset_free_mpc"][2] == "offset_free.yaml"


def test_run_flight_pid_example_and_its_figures(tmp_path):
    path = SOURCE / "examples" / "quadrotor_figure_eight.yaml"
    assert path in FLIGHTS
    out = tmp_path / "eight"
    res = trackmpc("run", path, "--out", out)
    assert res.returncode == 0, res.stdout + res.stderr
    assert sorted(p.name for p in out.iterdir()) == ["summary.json", "trace.csv"]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["kind"] == "flight"
    assert summary["scenario"]["controller"]["kind"] == "pid"
    assert all(math.isfinite(v) for v in summary["metrics"].values())
    rows = (out / "trace.csv").read_text().splitlines()
    assert len(rows) == summary["metrics"]["samples"] + 1
    from trackmpc.figures import flight
    paths = flight.flight(str(out), summary)
    assert [pathlib.Path(p).name for p in paths] == ["path.png", "error.png", "limits.png",
                                                    "disturbance.png"]
    assert all(pathlib.Path(p).stat().st_size > 1000 for p in paths)


def test_flight_variants_and_their_comparison_figures(tmp_path):
    """A PID flight file with variants: one folder per flight, kind "flight_comparison", and its
    figures (the quadrotor demo's file is the same shape with MPC flights)."""
    text = (SOURCE / "examples" / "quadrotor_figure_eight.yaml").read_text()
    path = tmp_path / "eights.yaml"
    path.write_text(text + "variants:\n  - name: as_is\n  - name: calm\n"
                           "    vehicle: {mass_scale: 1.0, wind: {mean: [0, 0, 0]}}\n")
    out = tmp_path / "eights"
    res = trackmpc("run", path, "--out", out)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "quadrotor_figure_eight/calm: " in res.stdout
    summary = json.loads((out / "summary.json").read_text())
    assert summary["kind"] == "flight_comparison"
    assert [r["name"] for r in summary["runs"]] == ["as_is", "calm"]
    calm, as_is = summary["runs"][1]["metrics"], summary["runs"][0]["metrics"]
    assert calm["rms_position_error_m"] < as_is["rms_position_error_m"]
    alone = trackmpc("run", SOURCE / "examples" / "quadrotor_figure_eight.yaml", "--out",
                     tmp_path / "alone")
    assert alone.returncode == 0
    # The variant without sections is the file itself: the same flight.
    assert ((out / "as_is" / "trace.csv").read_text()
            == (tmp_path / "alone" / "trace.csv").read_text())
    from trackmpc.figures import flight
    paths = flight.flight_comparison(str(out), summary)
    assert [pathlib.Path(p).name for p in paths] == ["path.png", "error.png", "limits.png",
                                                    "disturbance.png"]
    assert all(pathlib.Path(p).stat().st_size > 1000 for p in paths)


def test_flight_bad_key_exit_3_setup_failure_exit_4(tmp_path):
    text = (SOURCE / "examples" / "quadrotor_figure_eight.yaml").read_text()
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace("  a: 3\n", "  a: 3\n  radius: 2\n"))
    line = next(i for i, l in enumerate(bad.read_text().splitlines(), 1) if "radius" in l)
    for command in ("check", "run"):
        res = trackmpc(command, bad, *(["--out", tmp_path / "o"] if command == "run" else []))
        assert res.returncode == 3, res.stderr
        assert f"bad.yaml:{line}:3: planner.radius: unknown key" in res.stderr
    bad.write_text(text.replace("kind: pid\n", "kind: pid\n  translational: {tilt_max: 1.2}\n"))
    for command in ("check", "run"):
        res = trackmpc(command, bad, *(["--out", tmp_path / "o"] if command == "run" else []))
        assert res.returncode == 4, res.stderr
        assert "controller.translational.tilt_max: expected at most the airframe" in res.stderr


def test_sets_fig1(tmp_path):
    out = tmp_path / "sets"
    res = trackmpc("sets", SOURCE / "examples" / "fig1_tracking_mpc.yaml", "--out", out)
    assert res.returncode == 0, res.stdout + res.stderr
    summary = json.loads((out / "summary.json").read_text())
    names = {s["name"] for s in summary["sets"]}
    assert {"X_f(-2)", "X_3(-2)", "X_3(4.5)", "X_10(4.5)"} <= names
    assert "X_3(-2): " in res.stdout


def test_run_setup_failure_exit_4(tmp_path):
    text = (SOURCE / "examples" / "fig2_mpc_for_tracking.yaml").read_text()
    bad = tmp_path / "unbounded.yaml"
    bad.write_text(text.replace("x: {min: -5, max: 5}", "x: {min: -5, max: .inf}"))
    res = trackmpc("run", bad, "--out", tmp_path / "o")
    assert res.returncode == 4, res.stdout + res.stderr
    line = next(i for i, l in enumerate(bad.read_text().splitlines(), 1) if ".inf" in l)
    column = bad.read_text().splitlines()[line - 1].index(".inf") + 1
    assert f"unbounded.yaml:{line}:{column}: constraints.x.max: " in res.stderr
    assert trackmpc("check", bad).returncode == 4


def _error_line(res, command):
    prefix = f"trackmpc {command}: error: "
    assert res.stderr.startswith(prefix), res.stderr
    return res.stderr[len(prefix):].strip()


def test_check_is_a_dry_run_of_run(tmp_path):
    # A file that used to pass check and fail run: the state box omitted. Both now reject it
    # with the same located message and exit code 4 (valid file, impossible set-up).
    text = (SOURCE / "examples" / "fig2_mpc_for_tracking.yaml").read_text()
    bad = tmp_path / "nobox.yaml"
    bad.write_text(text.replace("  x: {min: -5, max: 5}\n", ""))
    checked = trackmpc("check", bad)
    ran = trackmpc("run", bad, "--out", tmp_path / "o")
    assert checked.returncode == 4, checked.stdout + checked.stderr
    assert ran.returncode == 4, ran.stdout + ran.stderr
    message = _error_line(checked, "check")
    assert message == _error_line(ran, "run")
    line = next(i for i, l in enumerate(bad.read_text().splitlines(), 1)
                if l.startswith("constraints:")) + 1
    assert message.startswith(f"{bad}:{line}:3: constraints.x.min: ")
    assert "not in the file" in message
    assert not (tmp_path / "o").exists()


def test_check_rejects_what_the_controller_rejects(tmp_path):
    text = (SOURCE / "examples" / "fig2_mpc_for_tracking.yaml").read_text()
    bad = tmp_path / "psd.yaml"
    bad.write_text(text.replace("  Q: 1\n", "  Q: [1, 0]\n"))
    res = trackmpc("check", bad)
    assert res.returncode == 4, res.stdout + res.stderr
    line = next(i for i, l in enumerate(bad.read_text().splitlines(), 1) if "Q: [1, 0]" in l)
    assert f"psd.yaml:{line}:6: controller.Q: expected a positive definite" in res.stderr
    res = trackmpc("sets", bad, "--out", tmp_path / "s")
    assert res.returncode == 4 and f"psd.yaml:{line}:6: controller.Q" in res.stderr


def test_unknown_solver_kind_is_an_error(tmp_path):
    text = (SOURCE / "examples" / "fig2_mpc_for_tracking.yaml").read_text()
    bad = tmp_path / "banana.yaml"
    bad.write_text(text.replace("solver: {tolerance", "solver: {kind: banana, tolerance"))
    for command in ("check", "run"):
        res = trackmpc(command, bad)
        assert res.returncode == 3, res.stdout + res.stderr
        line = next(i for i, l in enumerate(bad.read_text().splitlines(), 1) if "banana" in l)
        column = bad.read_text().splitlines()[line - 1].index("banana") + 1
        assert f"banana.yaml:{line}:{column}: controller.solver.kind: expected one of auto, " \
               "dense_active_set, riccati_ipm, ocp_solver, got 'banana'" in res.stderr
    good = tmp_path / "dense.yaml"
    good.write_text(text.replace("solver: {tolerance", "solver: {kind: dense_active_set, tolerance"))
    res = trackmpc("check", good)
    assert res.returncode == 0, res.stderr
    assert "solver       dense_active_set" in res.stdout


def test_plot_of_an_empty_folder_is_an_error(tmp_path):
    import sys
    res = subprocess.run([sys.executable, "-m", "trackmpc.plot", str(tmp_path)],
                         capture_output=True, text=True,
                         env=dict(os.environ, MPLBACKEND="Agg"), timeout=300)
    assert res.returncode == 1
    assert "no trackmpc results" in res.stderr


def test_demo_out_an_existing_file_exits_5_without_aborting(tmp_path):
    target = tmp_path / "a_file"
    target.write_text("not a directory\n")
    res = trackmpc("demo", "--out", target, "--only", "fig1")
    assert res.returncode == 5, res.stderr
    assert "cannot create the output directory" in res.stderr
    assert target.read_text() == "not a directory\n"


def test_periodic_demo_and_figures(tmp_path):
    """`trackmpc demo --only periodic` (examples/periodic_tracking.yaml): every QP optimal, the
    loops settle on their limit cycles (x(k+T) = x(k), y = y_r over the last period) within the
    constraints; then the generic figures of its output kinds."""
    import sys
    res = trackmpc("demo", "--only", "periodic", "--out", tmp_path)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "limit cycle V_p" in res.stdout and "limit cycle V_h" in res.stdout
    out = tmp_path / "periodic"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["kind"] == "comparison"
    assert [r["name"] for r in summary["runs"]] == [
        "periodic_square", "periodic_sine", "harmonic_sine"]
    by = {}
    for run in summary["runs"]:
        p = run["periodic"]
        by[run["name"]] = p
        T = p["period"]
        assert T == 20
        assert run["statistics"]["failed_steps"] == 0
        assert run["statistics"]["max_constraint_violation"] <= 1e-9
        assert p["last_period_max_abs_x_k_plus_T_minus_x_k"] < 1e-4
        assert p["last_period_max_abs_y_minus_y_r"] < 1e-3
        # Neither reference is reachable: a positive offset and a visible tracking error.
        assert p["limit_cycle_offset_cost"] > 1.0
        assert p["last_period_max_abs_y_minus_r"] > 0.5
        assert len(p["y_r_last"][0]) == T
        rows = (out / run["trace"]).read_text().splitlines()
        assert len(rows) == 1 + 10 * T
    # A harmonic is one periodic trajectory among all: V_h >= V_p on the same sinusoid.
    assert (by["harmonic_sine"]["limit_cycle_offset_cost"]
            >= by["periodic_sine"]["limit_cycle_offset_cost"] - 1e-6)
    res = subprocess.run([sys.executable, "-m", "trackmpc.plot", str(out)],
                         capture_output=True, text=True,
                         env=dict(os.environ, MPLBACKEND="Agg"), timeout=300)
    assert res.returncode == 0, res.stdout + res.stderr
    for d in (out, out / "harmonic_sine"):
        assert (d / "outputs.png").stat().st_size > 1000


def test_set_up_status_only_on_a_terminal(tmp_path):
    """Issue 16: set-up was silent (8 s before the first byte at N = 700). On a terminal, stderr
    shows what is being set up, then the bar; not when stderr is a pipe."""
    import pty
    fig2 = SOURCE / "examples" / "fig2_mpc_for_tracking.yaml"
    leader, follower = pty.openpty()
    proc = subprocess.Popen([str(CLI.resolve()), "run", str(fig2), "--out",
                             str(tmp_path / "tty")],
                            stdout=subprocess.DEVNULL, stderr=follower, cwd=tmp_path)
    os.close(follower)
    seen = _read_terminal(leader)
    assert proc.wait(timeout=300) == 0
    os.close(leader)
    text = seen.decode(errors="replace")
    assert "run fig2_mpc_for_tracking: setting up (controller, invariant sets) ..." in text
    # What the set-up is computing, down to the stage (trackmpc/core/progress.hpp); lines are
    # cut to the terminal's width (80 here: a fresh pty reports no size), keeping their end.
    assert "Gamma, the invariant set for tracking (4 dimensions) ..." in text
    assert "MPC for tracking (N = 3) / condensing the QP ..." in text
    assert "run fig2_mpc_for_tracking: X_3(4.5) ..." in text  # the sets: section's sets
    assert all(len(line) <= 80 + len("\x1b[K") for line in text.split("\r"))
    assert "run fig2_mpc_for_tracking [" in text  # the bar follows
    piped = trackmpc("run", fig2, "--out", tmp_path / "pipe")
    assert piped.returncode == 0
    assert "setting up" not in piped.stderr and "[" not in piped.stderr


def test_out_of_memory_is_said_in_words(tmp_path):
    """Issue 16: an allocation failure printed a bare 'std::bad_alloc'. A horizon below the
    set-up bound of docs/mpc.md "Sizes" (N = 1000 needs ~0.6 GB) in a process limited to 300 MB
    of address space: exit 4 and a sentence saying what ran out and what to change."""
    import resource
    text = (SOURCE / "examples" / "fig2_mpc_for_tracking.yaml").read_text()
    assert "  N: 3\n" in text
    text = text.replace("  N: 3\n", "  N: 1000\n").split("sets:")[0]
    f = tmp_path / "long.yaml"
    f.write_text(text)

    def limit():
        resource.setrlimit(resource.RLIMIT_AS, (300 * 2**20, 300 * 2**20))

    res = subprocess.run([str(CLI.resolve()), "run", str(f), "--out", str(tmp_path / "out")],
                         capture_output=True, text=True, preexec_fn=limit, timeout=300)
    assert res.returncode == 4, res.stderr
    assert "out of memory" in res.stderr and "horizon N" in res.stderr, res.stderr
    assert "bad_alloc" not in res.stderr
    assert not (tmp_path / "out").exists()
