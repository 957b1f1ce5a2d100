"""Campaigns from Python: the backends agree, failures are found and replay, bad files are
located, the CLI writes the outputs, the figures are drawn."""
import csv
import json
import os
import pathlib
import subprocess
import sys

import pytest

import trackmpc
from trackmpc import campaign

SOURCE = pathlib.Path(os.environ.get("TRACKMPC_SOURCE_DIR", pathlib.Path(__file__).parents[2]))
BUILD = pathlib.Path(os.environ.get("TRACKMPC_BUILD_DIR", SOURCE / "build"))
CLI = BUILD / "bin" / "trackmpc"
CAMPAIGNS = SOURCE / "examples" / "campaigns"


def small(tmp_path, name, cases, edit=lambda s: s):
    """examples/campaigns/NAME.yaml with `cases` cases (and `edit` applied), in tmp_path."""
    text = (CAMPAIGNS / f"{name}.yaml").read_text()
    text = edit(text).replace("base_file: ../", f"base_file: {SOURCE / 'examples'}/")
    lines = [f"  cases: {cases}" if line.startswith("  cases: ") else line
             for line in text.splitlines()]
    path = tmp_path / f"{name}.yaml"
    path.write_text("\n".join(lines) + "\n")
    return path


def comparable(rows, c):
    """The rows without the measured times (which differ on every run)."""
    keep = [k for k, m in enumerate(c.metric_names) if not trackmpc.Campaign.is_timing(m)]
    return [(r.index, r.outcome, r.reasons, [repr(r.values[k]) for k in keep]) for r in rows]


def broken_theorem1(text):
    """theorem1 with the standard tracking MPC (6) instead of the MPC for tracking and N <= 2:
    no artificial reference, so a reference change can leave it without a feasible plan (the
    seed's Fig. 1)."""
    text = text.replace("kind: mpc_for_tracking", "kind: tracking_mpc")
    text = text.replace("{integer: {min: 2, max: 10}}", "{integer: {min: 1, max: 2}}")
    text = text.replace("    offset_cost: {kind: state_quadratic, T_scale: 100}\n", "")
    return text[:text.index("  - path: controller.offset_cost")]


@pytest.fixture(scope="module")
def theorem1_serial(tmp_path_factory):
    path = small(tmp_path_factory.mktemp("t1"), "theorem1", 16)
    return path, campaign.run(path, backend="serial", progress=False)


def test_serial_rows_are_sorted_and_complete(theorem1_serial):
    _, res = theorem1_serial
    assert [r.index for r in res.rows] == list(range(16))
    assert not res.interrupted
    s = res.summary()
    assert s["kind"] == "campaign" and s["finished"] == 16
    assert sum(s["counts"].values()) == 16
    assert s["closed_loop_steps"] == sum(r.values[0] for r in res.rows)


def test_processes_backend_equals_serial(theorem1_serial):
    path, serial = theorem1_serial
    res = campaign.run(path, backend="processes", workers=2, progress=False)
    assert comparable(res.rows, res.campaign) == comparable(serial.rows, serial.campaign)


def test_local_dask_cluster_with_two_workers_equals_serial(theorem1_serial):
    distributed = pytest.importorskip("distributed")
    path, serial = theorem1_serial
    # Loopback only; threads (processes=False) start in well under a second, and the cases
    # release the GIL.
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  protocol="tcp", host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        assert len(cluster.workers) == 2
        res = campaign.run(path, backend="dask", scheduler=cluster.scheduler_address,
                           progress=False)
    assert comparable(res.rows, res.campaign) == comparable(serial.rows, serial.campaign)


def test_broken_controller_fails_and_the_failing_case_replays(tmp_path):
    path = small(tmp_path, "theorem1", 24, broken_theorem1)
    out = tmp_path / "out"
    res = campaign.run(path, backend="serial", progress=False, out=out, worst=0)
    failed = [r for r in res.rows if r.outcome == "failed"]
    assert failed, [(r.outcome, r.reasons) for r in res.rows]
    s = json.loads((out / "summary.json").read_text())
    assert s["failed_checks"].get("feasibility", 0) >= 1
    names = res.campaign.metric_names
    for r in failed:
        case = out / "failing" / f"case_{r.index}.yaml"
        assert case.exists()
        run = trackmpc.run_scenario(trackmpc.load_scenario(str(case)))
        assert run.statistics.failed_steps == r.values[names.index("failed_steps")]
    r = next(r for r in failed if "feasibility" in r.reasons)
    if CLI.exists():
        res = subprocess.run([str(CLI), "run", str(out / "failing" / f"case_{r.index}.yaml"),
                              "--out", str(tmp_path / "replay")], capture_output=True, text=True)
        assert res.returncode == 1, res.stdout + res.stderr  # a step did not solve


def test_campaign_folder_is_replaced_as_a_whole(tmp_path):
    """Issue 16: a reused campaign folder kept files of the earlier run beside the new ones
    (written case by case into it). Now the folder is exchanged as a whole: nothing of the
    earlier run stays, no temporary remains, and a folder that is not a result is refused."""
    out = tmp_path / "runs" / "out"
    broken = small(tmp_path, "theorem1", 24, broken_theorem1)
    campaign.run(broken, backend="serial", progress=False, out=out, worst=1)
    assert (out / "failing").is_dir() and (out / "worst").is_dir()
    (out / "figure_of_the_earlier_run.png").write_text("old")
    healthy = small(tmp_path, "qp", 4)
    campaign.run(healthy, backend="serial", progress=False, out=out)
    assert sorted(p.name for p in out.iterdir()) == ["cases.csv", "summary.json"]
    assert json.loads((out / "summary.json").read_text())["finished"] == 4
    assert [p.name for p in (tmp_path / "runs").iterdir()] == ["out"]  # no .out.tmp-*, .out.old-*
    mine = tmp_path / "runs" / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("keep")
    with pytest.raises(trackmpc.Error, match="mine"):
        campaign.run(healthy, backend="serial", progress=False, out=mine)
    assert sorted(p.name for p in mine.iterdir()) == ["notes.txt"]


def test_cases_csv_has_one_row_per_case(tmp_path):
    path = small(tmp_path, "qp", 30)
    out = tmp_path / "out"
    res = campaign.run(path, backend="serial", progress=False, out=out)
    with open(out / "cases.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [int(r["index"]) for r in rows] == list(range(30))
    assert all(r["outcome"] == "ok" for r in rows), [r["reasons"] for r in rows]
    assert set(res.campaign.metric_names) <= set(rows[0])


@pytest.mark.parametrize("edit, line, words", [
    (lambda s: s.replace("path: controller.N", "path: controller.M"), None, "unknown field path"),
    (lambda s: s.replace("{min: 0.9, max: 0.99}", "{min: 0.99, max: 0.9}"), None, "min > max"),
    (lambda s: s.replace("  cases: 6000", "  cases: 0"), None, "at least one case"),
])
def test_bad_campaign_files_name_file_and_line(tmp_path, edit, line, words):
    text = edit((CAMPAIGNS / "theorem1.yaml").read_text())
    bad = tmp_path / "bad.yaml"
    bad.write_text(text)
    with pytest.raises(trackmpc.ParseError) as e:
        trackmpc.Campaign.load(str(bad))
    assert words in str(e.value)
    key = {"unknown field path": "controller.M", "min > max": "min: 0.99",
           "at least one case": "cases: 0"}[words]
    expected = next(i for i, l in enumerate(text.splitlines(), 1) if key in l)
    assert str(e.value).startswith(f"{bad}:{expected}:")


@pytest.mark.skipif(not CLI.exists(), reason="trackmpc binary not built")
def test_cli_campaign_writes_outputs_and_replays_a_case(tmp_path):
    path = small(tmp_path, "offset_free", 6)
    env = dict(os.environ)
    res = subprocess.run([str(CLI), "campaign", str(path), "--backend", "serial", "--out",
                          str(tmp_path / "o"), "--no-progress"], capture_output=True, text=True,
                         env=env, timeout=300)
    assert res.returncode == 0, res.stdout + res.stderr
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert s["counts"]["ok"] == 6
    res = subprocess.run([str(CLI), "campaign", str(path), "--case", "2"], capture_output=True,
                         text=True, timeout=60)
    assert res.returncode == 0 and res.stdout.startswith("case 2: ok"), res.stdout + res.stderr
    res = subprocess.run([str(CLI), "campaign", str(path), "--scheduler", "tcp://x:1"],
                         capture_output=True, text=True)
    assert res.returncode == 2


def test_run_rejects_bad_arguments(tmp_path):
    path = small(tmp_path, "qp", 2)
    with pytest.raises(ValueError, match="backend"):
        campaign.run(path, backend="threads")
    with pytest.raises(ValueError, match="scheduler"):
        campaign.run(path, backend="serial", scheduler="tcp://127.0.0.1:1")


def test_campaign_figures(tmp_path):
    pytest.importorskip("matplotlib")
    path = small(tmp_path, "theorem1", 8)
    out = tmp_path / "out"
    campaign.run(path, backend="serial", progress=False, out=out, worst=1)
    res = subprocess.run([sys.executable, "-m", "trackmpc.plot", str(out)], capture_output=True,
                         text=True, timeout=300)
    assert res.returncode == 0, res.stdout + res.stderr
    assert (out / "campaign_ecdf.png").exists()
    assert (out / "campaign_worst.png").exists()
