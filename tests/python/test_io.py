"""Scenario files and results from Python."""
import json
import os
import pathlib

import numpy as np
import pytest

import trackmpc

SOURCE = pathlib.Path(os.environ.get("TRACKMPC_SOURCE_DIR", pathlib.Path(__file__).parents[2]))
EXAMPLES = sorted(p for p in (SOURCE / "examples").glob("*.yaml")
                  if not p.name.startswith("plan_")
                  and "\nkind: flight\n" not in "\n" + p.read_text())


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_every_example_loads(path):
    s = trackmpc.load_scenario(str(path))
    assert s.name == path.stem
    assert s.steps >= 1
    assert s.x0.shape == (s.nx,)
    settings = json.loads(s.to_json())
    assert settings["controller"]["kind"] == s.controller_kind


def test_fig2_values():
    s = trackmpc.load_scenario(str(SOURCE / "examples" / "fig2_mpc_for_tracking.yaml"))
    np.testing.assert_array_equal(s.A, [[1, 1], [0, 1]])
    assert s.horizon == 3
    assert s.reference_at(30.0)[0] == 4.5
    assert s.reference_at(31.0)[0] == -2.0
    line, column = s.locate("controller.N")
    assert line > 0 and column > 0
    assert "mpc_for_tracking" in s.describe()
    trackmpc.check_scenario(s)  # the set-up `trackmpc check` does


def test_check_scenario_raises_at_the_key():
    text = (SOURCE / "examples" / "fig2_mpc_for_tracking.yaml").read_text()
    s = trackmpc.parse_scenario(text.replace("  R: 1\n", "  R: [1, -1]\n"), "bad.yaml")
    line = next(i for i, l in enumerate(text.splitlines(), 1) if l.strip() == "R: 1")
    with pytest.raises(trackmpc.ParseError, match=rf"bad\.yaml:{line}:6: controller\.R: "):
        trackmpc.check_scenario(s)
    with pytest.raises(trackmpc.ParseError, match=rf"bad\.yaml:{line}:6: controller\.R: "):
        trackmpc.run_scenario(s)


def test_bad_files_raise_parse_error_with_line_numbers(tmp_path):
    text = (SOURCE / "examples" / "fig2_mpc_for_tracking.yaml").read_text()
    lines = text.splitlines()
    b_line = next(i for i, l in enumerate(lines, 1) if l.strip().startswith("B:"))
    bad = text.replace("B: [[0, 0.5], [1, 0.5]]", "B: [[0, 0.5], [1, 0.5], [1, 1]]")
    with pytest.raises(trackmpc.ParseError, match=rf"bad\.yaml:{b_line}:6: model\.B: expected"):
        trackmpc.parse_scenario(bad, "bad.yaml")
    path = tmp_path / "nan.yaml"
    path.write_text(text.replace("A: [[1, 1], [0, 1]]", "A: [[1, .nan], [0, 1]]"))
    with pytest.raises(trackmpc.ParseError, match=r"nan\.yaml:\d+:11: model\.A: .*NaN"):
        trackmpc.load_scenario(str(path))
    with pytest.raises(trackmpc.ParseError, match="unknown key"):
        trackmpc.parse_scenario(text + "extra: 1\n")
    assert issubclass(trackmpc.ParseError, trackmpc.Error)


def test_write_text_atomic(tmp_path):
    trackmpc.write_text_atomic(str(tmp_path / "a.txt"), "hello")
    assert (tmp_path / "a.txt").read_text() == "hello"
    with pytest.raises(trackmpc.Error):
        trackmpc.write_text_atomic(str(tmp_path / "missing" / "a.txt"), "x")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt"]


def test_run_plan_from_python(tmp_path):
    p = trackmpc.load_plan(str(SOURCE / "examples" / "plan_primitive.yaml"))
    assert p.kind == "primitive"
    r = trackmpc.run_plan(p, str(tmp_path / "plan"))
    assert r.feasible
    assert r.samples.shape[1] == 15
    np.testing.assert_allclose(r.samples[-1, 1:4], [1, 0, 1], atol=1e-12)
    assert (tmp_path / "plan" / "trajectory.csv").exists()


def test_run_plan_tiny_replanning_duration(tmp_path):
    """duration: 1.0e-12 crashed run_plan (zero calls); it is now refused at the key (below one
    sample_time; tests/bad_input), and the shortest run accepted, one sample_time, is one period."""
    text = (SOURCE / "examples" / "plan_replanning.yaml").read_text()
    assert "  duration: 4\n" in text and "sample_time: 0.02\n" in text
    path = tmp_path / "tiny.yaml"
    path.write_text(text.replace("  duration: 4\n", "  duration: 1.0e-12\n"))
    with pytest.raises(trackmpc.ParseError, match="replanning.duration: expected at least"):
        trackmpc.load_plan(str(path))
    path.write_text(text.replace("  duration: 4\n", "  duration: 0.02\n"))
    r = trackmpc.run_plan(trackmpc.load_plan(str(path)), "")
    assert r.samples.shape == (6, 15) and np.all(np.isfinite(r.samples))
    summary = json.loads(r.summary_json)
    assert summary["calls"] == 1 and summary["fallback"] == "keep last feasible"


def test_run_scenario_from_python(tmp_path):
    s = trackmpc.load_scenario(str(SOURCE / "examples" / "fig2_mpc_for_tracking.yaml"))
    r = trackmpc.run_scenario(s, str(tmp_path / "fig2"))
    assert r.statistics.steps == 60 and r.statistics.failed_steps == 0
    x = r.trace.x
    assert x.shape == (60, 2)
    np.testing.assert_allclose(x[-1], [-2.0, 0.0], atol=1e-3)
    assert r.trace.r_a[0, 0] < 0  # theory.md B.5
    assert np.all(np.abs(r.trace.u) <= 0.3 + 1e-7)
    summary = json.loads((tmp_path / "fig2" / "summary.json").read_text())
    assert summary["statistics"]["steps"] == 60


def test_cstr_plant_kind_from_python(tmp_path):
    """plant.kind cstr, model.kind linearised_plant, controller.outputs through run_scenario:
    the file's own run is the paper's disturbance model (n_d = 3), offset-free in c and h."""
    s = trackmpc.load_scenario(str(SOURCE / "examples" / "cstr_offset_free.yaml"))
    r = trackmpc.run_scenario(s, str(tmp_path / "cstr"))
    assert r.statistics.failed_steps == 0
    assert r.trace.y.shape == (61, 3) and r.trace.r.shape == (61, 2)
    np.testing.assert_array_equal(s.reference_at(30.0), [0.0, 0.0])
    errors = np.asarray(r.statistics.final_tracking_errors)
    assert errors.shape == (2,) and np.all(errors < 1e-9)
    assert abs(r.trace.d_hat[-1, 2]) > 1e-3  # the inlet-flow step was seen
    header = (tmp_path / "cstr" / "trace.csv").read_text().splitlines()[0].split(",")
    assert "r2" in header and "r3" not in header and "y3" in header
    summary = json.loads((tmp_path / "cstr" / "summary.json").read_text())
    assert summary["scenario"]["plant"]["kind"] == "cstr"
    assert summary["scenario"]["controller"]["outputs"] == [1, 3]


def test_periodic_and_harmonic_kinds_from_python():
    """controller kinds periodic_mpc_for_tracking / harmonic_mpc_for_tracking and the periodic
    reference through run_scenario: the loop settles on its limit cycle (x(k+T) = x(k), y = y_r)."""
    text = (SOURCE / "examples" / "periodic_tracking.yaml").read_text()
    base = text.split("variants:")[0]
    for kind in ("periodic_mpc_for_tracking", "harmonic_mpc_for_tracking"):
        s = trackmpc.parse_scenario(base.replace("kind: periodic_mpc_for_tracking", "kind: " + kind))
        assert s.controller_kind == kind
        r = trackmpc.run_scenario(s)
        assert r.statistics.failed_steps == 0
        facts = json.loads(r.controller_json)
        assert facts["kind"] == kind and facts["period"] == 20
        x, y, ra = r.trace.x, r.trace.y, r.trace.r_a
        assert np.max(np.abs(x[-20:] - x[-40:-20])) < 1e-4
        assert np.max(np.abs(y[-20:, 0] - ra[-20:, 0])) < 1e-3
    with pytest.raises(trackmpc.ParseError, match="controller.period"):
        trackmpc.parse_scenario(base.replace("  N: 5", "  N: 5\n  period: 0"))


def test_run_scenario_answers_ctrl_c(tmp_path):
    """Issue 16: run_scenario ignored Ctrl-C for the whole run (the GIL is released). A run of
    10^6 samples is interrupted once it has started: KeyboardInterrupt, nothing written."""
    import signal
    import subprocess
    import sys
    import time
    text = (SOURCE / "examples" / "fig2_mpc_for_tracking.yaml").read_text()
    assert "duration: 60\n" in text
    long_file = tmp_path / "long.yaml"
    long_file.write_text(text.replace("duration: 60\n", "duration: 1000000\n"))
    code = ("import sys, trackmpc\n"
            f"s = trackmpc.load_scenario({str(long_file)!r})\n"
            "print('started', flush=True)\n"
            f"trackmpc.run_scenario(s, {str(tmp_path / 'out')!r})\n"
            "print('finished', flush=True)\n")
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=dict(os.environ))
    assert proc.stdout.readline().strip() == "started"
    time.sleep(1.0)  # into the C++ loop (10^6 samples take far longer), not the print before it
    proc.send_signal(signal.SIGINT)
    try:
        out, err = proc.communicate(timeout=120)
    except subprocess.TimeoutExpired:
        proc.kill()
        raise AssertionError("run_scenario did not answer SIGINT")
    assert "finished" not in out
    assert proc.returncode != 0 and "KeyboardInterrupt" in err, err
    assert not (tmp_path / "out").exists()
