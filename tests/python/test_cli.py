"""The trackmpc command line on the examples: exit codes, messages, outputs."""
import json
import os
import pathlib
import subprocess

import pytest

SOURCE = pathlib.Path(os.environ.get("TRACKMPC_SOURCE_DIR", pathlib.Path(__file__).parents[2]))
BUILD = pathlib.Path(os.environ.get("TRACKMPC_BUILD_DIR", SOURCE / "build"))
CLI = BUILD / "bin" / "trackmpc"
EXAMPLES = sorted((SOURCE / "examples").glob("*.yaml"))
SCENARIOS = [p for p in EXAMPLES if not p.name.startswith("plan_")]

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
