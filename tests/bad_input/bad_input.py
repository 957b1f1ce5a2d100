#!/usr/bin/env python3
"""Runs the bad-input suite of cases.py (docs/bad_input.md).

    bad_input.py --list [--no-python]  the case ids, one a line (CMake makes a ctest entry of
                                       each; --no-python: only the command-line cases)
    bad_input.py ID [ID...]      runs these cases; exit 0 when all pass
    bad_input.py                 runs every case and prints a summary

Each case runs in a fresh temporary folder (its working directory): a command-line case writes
its input file there as `in.yaml` (or what the case names), runs `trackmpc ARGS` or
`/usr/bin/python3 -m trackmpc.plot ARGS`, and checks the exit code, that stderr names what the
case expects (every `msg` substring, and `in.yaml:LINE:` for the line of `at`) and that nothing
was left behind but what existed before (no half-written result, no temporary file). A Python
case executes its snippet and checks the exception's type and message the same way.
"""
import os
import pathlib
import subprocess
import sys
import tempfile
import traceback

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import cases as table  # noqa: E402

SOURCE = pathlib.Path(os.environ.get("TRACKMPC_SOURCE_DIR", HERE.parents[1])).resolve()
BUILD = pathlib.Path(os.environ.get("TRACKMPC_BUILD_DIR", SOURCE / "build")).resolve()
CLI = BUILD / "bin" / "trackmpc"
PYTHON = "/usr/bin/python3"


def snapshot(root):
    """Every file and folder below root (relative paths)."""
    return {str(p.relative_to(root)) for p in root.rglob("*")}


def located(case, text):
    """The file:line: prefix the message must carry for case.at (None: no line asked)."""
    if case.at is None:
        return None
    for i, line in enumerate(text.splitlines(), 1):
        if case.at in line:
            return f"{case.input_name}:{i}:"
    raise AssertionError(f"case {case.id}: `at` text {case.at!r} is not in its input")


def check_message(case, message, prefix):
    problems = []
    for m in case.msg:
        if m not in message:
            problems.append(f"message lacks {m!r}")
    if prefix is not None and prefix not in message:
        problems.append(f"message lacks the location {prefix!r}")
    for bad in case.not_msg:
        if bad in message:
            problems.append(f"message says {bad!r} (misleading)")
    return problems


def run_command_case(case, work):
    text = case.input_text()
    if text is not None:
        (work / case.input_name).write_text(text)
    for setup in case.setup:
        setup(work)
    before = snapshot(work)
    argv = [a.replace("{src}", str(SOURCE)) for a in case.argv]
    if case.plot:
        cmd = [PYTHON, "-m", "trackmpc.plot", *argv]
    else:
        cmd = [str(CLI), *argv]
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONPATH=str(BUILD / "python"))
    try:
        res = subprocess.run(cmd, cwd=work, capture_output=True, text=True, env=env,
                             timeout=case.timeout, stdin=subprocess.DEVNULL)
    except subprocess.TimeoutExpired:
        return [f"no answer within {case.timeout} s (a hang, or a refusal that comes too late)"]
    problems = []
    if res.returncode != case.rc:
        problems.append(f"exit code {res.returncode}, expected {case.rc}")
    message = res.stderr if case.stream == "stderr" else res.stdout + res.stderr
    problems += check_message(case, message, located(case, text or ""))
    after = snapshot(work)
    left = sorted(after - before)
    if case.rc not in (0, 1) and left:
        problems.append(f"left behind after a failure: {left}")
    temps = [p for p in after if ".tmp" in pathlib.Path(p).name]
    if temps:
        problems.append(f"temporary files left: {sorted(temps)}")
    if problems:
        problems.append(f"stderr: {res.stderr.strip()[-1500:]}")
    return problems


def run_python_case(case, work):
    sys.path.insert(0, str(BUILD / "python"))
    import numpy as np
    import trackmpc
    text = case.input_text()
    if text is not None:
        (work / case.input_name).write_text(text)
    for setup in case.setup:
        setup(work)
    before = snapshot(work)
    namespace = {"trackmpc": trackmpc, "np": np, "EXAMPLES": SOURCE / "examples",
                 "WORK": work}
    cwd = os.getcwd()
    os.chdir(work)
    try:
        exec(compile(case.python, f"<case {case.id}>", "exec"), namespace)
    except Exception as e:  # noqa: BLE001 - the exception is what the case checks
        names = {c.__name__ for c in type(e).__mro__}
        problems = []
        if case.exc not in names:
            problems.append(f"raised {type(e).__name__}, expected {case.exc}")
        problems += check_message(case, str(e), located(case, text or ""))
        if problems:
            problems.append(f"message: {e}")
        left = sorted(snapshot(work) - before)
        if left:
            problems.append(f"left behind after a failure: {left}")
        return problems
    finally:
        os.chdir(cwd)
    return [f"no exception, expected {case.exc}"]


def run_case(case):
    with tempfile.TemporaryDirectory(prefix="bad_input_") as d:
        work = pathlib.Path(d)
        if case.python is not None:
            return run_python_case(case, work)
        return run_command_case(case, work)


def main(argv):
    by_id = {c.id: c for c in table.CASES}
    if len(by_id) != len(table.CASES):
        print("duplicate case ids", file=sys.stderr)
        return 2
    if argv[:1] == ["--list"]:
        # --list --no-python: the cases that need neither the Python module nor the plotter
        # (a build without Python, e.g. the sanitizer build, still runs the command-line cases).
        keep = [c.id for c in table.CASES
                if "--no-python" not in argv or (c.python is None and not c.plot)]
        print("\n".join(keep))
        return 0
    chosen = [by_id[i] for i in argv] if argv else table.CASES
    failed = 0
    for case in chosen:
        try:
            problems = run_case(case)
        except Exception:  # noqa: BLE001 - a broken case is a failed case
            problems = [traceback.format_exc()]
        if problems:
            failed += 1
            print(f"FAIL {case.id}: {case.what}\n  " + "\n  ".join(problems))
        elif argv:
            print(f"ok {case.id}")
    if not argv:
        print(f"{len(chosen) - failed} of {len(chosen)} cases pass")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
