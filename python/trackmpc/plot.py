"""Figures for trackmpc results: ``python3 -m trackmpc.plot DIR [DIR ...]``.

Walks each DIR and its subdirectories, reads every ``summary.json`` and dispatches on its
``"kind"`` field to a figure maker, one per kind of output: the ``KINDS`` of the modules in
``trackmpc.figures`` (discovered with pkgutil) and, for the results of ``trackmpc run``
(kinds ``"closed_loop"`` and, for a file with variants, ``"comparison"``), ``trackmpc sets``
(kind ``"sets"``) and ``trackmpc plan`` (kind ``"plan"``), the generic makers defined here. Each maker writes PNG and
SVG files into the result directory and returns their paths. Uses matplotlib's Agg backend.

Exit status: 0 when every result was drawn, 1 when a figure maker failed or a kind is unknown,
2 for a bad command line.
"""
import argparse
import csv
import importlib
import json
import math
import os
import pathlib
import pkgutil
import sys
import traceback

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def _save(fig, result_dir, stem):
    paths = []
    for ext in ("png", "svg"):
        path = pathlib.Path(result_dir) / f"{stem}.{ext}"
        fig.savefig(path, dpi=120, bbox_inches="tight")
        paths.append(path)
    plt.close(fig)
    return paths


def read_trace(path):
    """trace.csv -> dict of column name -> list (floats; 'status' stays text)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, data = rows[0], rows[1:]
    columns = {name: [] for name in header}
    for row in data:
        for name, value in zip(header, row):
            columns[name].append(value if name == "status" else float(value))
    return columns


def _columns(trace, prefix):
    names = []
    i = 1
    while f"{prefix}{i}" in trace:
        names.append(f"{prefix}{i}")
        i += 1
    return names


def _finite(v):
    return v is not None and math.isfinite(v)


def _reference_columns(scenario, ys):
    """y column name -> index i of its reference column r{i} (None when the output is not
    controlled): controller.outputs (1-based) lists the controlled outputs, all by default."""
    outputs = scenario.get("controller", {}).get("outputs")
    if not outputs:
        return {y: i for i, y in enumerate(ys, 1)}
    return {y: (outputs.index(i) + 1 if i in outputs else None) for i, y in enumerate(ys, 1)}


def plot_closed_loop(result_dir, summary):
    """Outputs vs reference and artificial reference, inputs vs limits, phase plane if n = 2."""
    result_dir = pathlib.Path(result_dir)
    trace = read_trace(result_dir / summary.get("trace", "trace.csv"))
    t = trace["t"]
    name = summary.get("name", result_dir.name)
    scenario = summary.get("scenario", {})
    written = []

    ys = _columns(trace, "y")
    refs = _reference_columns(scenario, ys)
    fig, axes = plt.subplots(len(ys), 1, figsize=(7, 2.6 * len(ys)), sharex=True, squeeze=False)
    for i, y in enumerate(ys, 1):
        ax = axes[i - 1][0]
        if refs[y] is not None:
            ax.step(t, trace[f"r{refs[y]}"], where="post", color="k", ls="--", lw=1, label="r")
            ax.step(t, trace[f"ra{refs[y]}"], where="post", color="tab:orange", lw=1.2,
                    label="r_a (artificial reference)")
        ax.plot(t, trace[y], color="tab:blue", marker=".", ms=3, lw=1.2, label="y")
        ax.set_ylabel(f"y{i}")
        ax.grid(alpha=0.3)
    axes[0][0].legend(loc="best", fontsize=8)
    axes[-1][0].set_xlabel("t [s]")
    fig.suptitle(f"{name}: outputs")
    written += _save(fig, result_dir, "outputs")

    us = _columns(trace, "u")
    limits = scenario.get("constraints", {}).get("u", {})
    u_min, u_max = limits.get("min", []), limits.get("max", [])
    fig, axes = plt.subplots(len(us), 1, figsize=(7, 2.2 * len(us)), sharex=True, squeeze=False)
    for j, u in enumerate(us):
        ax = axes[j][0]
        ax.step(t, trace[u], where="post", color="tab:green", lw=1.2, label=u)
        for bound in (u_min[j] if j < len(u_min) else None, u_max[j] if j < len(u_max) else None):
            if _finite(bound):
                ax.axhline(bound, color="tab:red", ls=":", lw=1)
        ax.set_ylabel(u)
        ax.grid(alpha=0.3)
    axes[-1][0].set_xlabel("t [s]")
    fig.suptitle(f"{name}: inputs (dotted: limits)")
    written += _save(fig, result_dir, "inputs")

    xs = _columns(trace, "x")
    if len(xs) == 2:
        fig, ax = plt.subplots(figsize=(6, 5))
        box = scenario.get("constraints", {}).get("x", {})
        lo, hi = box.get("min", [None, None]), box.get("max", [None, None])
        if all(_finite(v) for v in (lo[0], lo[1], hi[0], hi[1])):
            ax.add_patch(plt.Rectangle((lo[0], lo[1]), hi[0] - lo[0], hi[1] - lo[1], fill=False,
                                       ec="0.5", ls="--", label="state constraints"))
            ax.set_xlim(lo[0] - 0.1 * (hi[0] - lo[0]), hi[0] + 0.1 * (hi[0] - lo[0]))
            ax.set_ylim(lo[1] - 0.1 * (hi[1] - lo[1]), hi[1] + 0.1 * (hi[1] - lo[1]))
        sets_file = result_dir / "sets.json"
        if sets_file.exists():
            _draw_polygons(ax, json.loads(sets_file.read_text()).get("sets", []))
        ax.plot(trace["x1"], trace["x2"], "o-", color="tab:blue", ms=3, lw=1, label="x(k)")
        ax.plot(trace["x1"][:1], trace["x2"][:1], "k*", ms=10, label="x(0)")
        ax.set_xlabel("x1")
        ax.set_ylabel("x2")
        ax.grid(alpha=0.3)
        ax.legend(loc="best", fontsize=8)
        ax.set_title(f"{name}: phase plane")
        written += _save(fig, result_dir, "phase")
    return written


def _draw_polygons(ax, sets):
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, s in enumerate(sets):
        v = s.get("vertices", [])
        if len(v) < 2:
            continue
        closed = v + v[:1]
        ax.fill([p[0] for p in closed], [p[1] for p in closed], alpha=0.12,
                color=colors[k % len(colors)])
        ax.plot([p[0] for p in closed], [p[1] for p in closed], color=colors[k % len(colors)],
                lw=1.2, ls=s.get("style", "-"), label=s.get("label", s.get("name", f"set {k}")))


def plot_sets(result_dir, summary):
    """Every 2-D set of a `trackmpc sets` result (summary["sets"]: name, label, vertices)."""
    result_dir = pathlib.Path(result_dir)
    sets = summary.get("sets", [])
    fig, ax = plt.subplots(figsize=(7, 5))
    _draw_polygons(ax, sets)
    for p in summary.get("points", []):
        ax.plot([p["x"][0]], [p["x"][1]], "k*", ms=10)
        ax.annotate(p.get("label", ""), p["x"][:2], textcoords="offset points", xytext=(5, 5))
    coords = summary.get("coordinates", ["x1", "x2"])
    ax.set_xlabel(coords[0])
    ax.set_ylabel(coords[1])
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title(f"{summary.get('name', result_dir.name)}: sets")
    return _save(fig, result_dir, "sets")


def plot_plan(result_dir, summary):
    """A `trackmpc plan` result: path (top and side views), positions, thrust and rate vs limits."""
    result_dir = pathlib.Path(result_dir)
    tr = read_trace(result_dir / summary.get("trajectory", "trajectory.csv"))
    name = summary.get("name", result_dir.name)
    veh = summary.get("vehicle", {})
    written = []
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.5))
    ax1.plot(tr["px"], tr["py"], color="tab:blue")
    ax1.set_xlabel("x [m]")
    ax1.set_ylabel("y [m]")
    ax1.set_aspect("equal", adjustable="datalim")
    ax2.plot(tr["px"], tr["pz"], color="tab:blue")
    ax2.set_xlabel("x [m]")
    ax2.set_ylabel("z [m]")
    for p in summary.get("points", []):
        ax1.plot(p[0], p[1], "ks", ms=5)
        ax2.plot(p[0], p[2], "ks", ms=5)
    for ax in (ax1, ax2):
        ax.plot(tr["px"][:1], [tr["py"], tr["pz"]][ax is ax2][:1], "g*", ms=10)
        ax.grid(alpha=0.3)
    fig.suptitle(f"{name}: path ({summary.get('plan_kind', 'plan')})")
    written += _save(fig, result_dir, "path")

    fig, axes = plt.subplots(3, 1, figsize=(7, 7), sharex=True)
    for axis in "xyz":
        axes[0].plot(tr["t"], tr[f"p{axis}"], label=f"p{axis}")
        axes[1].plot(tr["t"], tr[f"v{axis}"], label=f"v{axis}")
    axes[0].set_ylabel("position [m]")
    axes[1].set_ylabel("velocity [m/s]")
    axes[0].legend(fontsize=8)
    axes[2].plot(tr["t"], tr["thrust"], color="tab:red", label="thrust f [m/s²]")
    for key in ("f_min", "f_max"):
        if _finite(veh.get(key)):
            axes[2].axhline(veh[key], color="tab:red", ls=":", lw=1)
    ax_rate = axes[2].twinx()
    ax_rate.plot(tr["t"], tr["rate"], color="tab:purple", label="|ω_xy| [rad/s]")
    if _finite(veh.get("omega_max")):
        ax_rate.axhline(veh["omega_max"], color="tab:purple", ls=":", lw=1)
    axes[2].set_ylabel("thrust [m/s²]")
    ax_rate.set_ylabel("rate [rad/s]")
    axes[2].set_xlabel("t [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.suptitle(f"{name}: states and inputs (dotted: limits)")
    written += _save(fig, result_dir, "inputs")
    return written


def plot_comparison(result_dir, summary):
    """The runs of a scenario with `variants:` drawn together: every run's outputs against its
    reference, its inputs against the limits, and (n = 2) every trajectory in the phase plane
    over the file's sets (sets.json). Each run's own figures are drawn from its folder."""
    result_dir = pathlib.Path(result_dir)
    runs = summary.get("runs", [])
    traces = [read_trace(result_dir / r["trace"]) for r in runs]
    name = summary.get("name", result_dir.name)
    scenario = summary.get("scenario", {})
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    written = []

    ys = _columns(traces[0], "y")
    refs = _reference_columns(scenario, ys)
    fig, axes = plt.subplots(len(ys), 1, figsize=(8, 2.8 * len(ys)), sharex=True, squeeze=False)
    for i in range(1, len(ys) + 1):
        ax = axes[i - 1][0]
        for k, (run, tr) in enumerate(zip(runs, traces)):
            c = colors[k % len(colors)]
            if refs[f"y{i}"] is not None:
                ax.step(tr["t"], tr[f"r{refs[f'y{i}']}"], where="post", color=c, ls="--", lw=0.9)
            ax.plot(tr["t"], tr[f"y{i}"], color=c, marker=".", ms=3, lw=1.2,
                    label=f"{run['name']}: y (dashed: r)")
        ax.set_ylabel(f"y{i}")
        ax.grid(alpha=0.3)
    axes[0][0].legend(loc="best", fontsize=8)
    axes[-1][0].set_xlabel("t [s]")
    fig.suptitle(f"{name}: outputs of the runs")
    written += _save(fig, result_dir, "outputs")

    us = _columns(traces[0], "u")
    limits = scenario.get("constraints", {}).get("u", {})
    u_min, u_max = limits.get("min", []), limits.get("max", [])
    fig, axes = plt.subplots(len(us), 1, figsize=(8, 2.2 * len(us)), sharex=True, squeeze=False)
    for j, u in enumerate(us):
        ax = axes[j][0]
        for k, (run, tr) in enumerate(zip(runs, traces)):
            ax.step(tr["t"], tr[u], where="post", color=colors[k % len(colors)], lw=1.2,
                    label=run["name"])
        for bound in (u_min[j] if j < len(u_min) else None, u_max[j] if j < len(u_max) else None):
            if _finite(bound):
                ax.axhline(bound, color="tab:red", ls=":", lw=1)
        ax.set_ylabel(u)
        ax.grid(alpha=0.3)
    axes[0][0].legend(loc="best", fontsize=8)
    axes[-1][0].set_xlabel("t [s]")
    fig.suptitle(f"{name}: inputs of the runs (dotted: limits)")
    written += _save(fig, result_dir, "inputs")

    estimated = [(run, tr) for run, tr in zip(runs, traces) if _columns(tr, "dhat")]
    if estimated:
        fig, ax = plt.subplots(figsize=(8, 3))
        for k, (run, tr) in enumerate(estimated):
            for d in _columns(tr, "dhat"):
                ax.plot(tr["t"], tr[d], color=colors[k % len(colors)], lw=1.2,
                        label=f"{run['name']}: {d}")
        ax.set_xlabel("t [s]")
        ax.set_ylabel("estimated disturbance")
        ax.grid(alpha=0.3)
        ax.legend(loc="best", fontsize=8)
        fig.suptitle(f"{name}: the estimators' disturbance estimates")
        written += _save(fig, result_dir, "disturbance")

    if len(_columns(traces[0], "x")) == 2:
        fig, ax = plt.subplots(figsize=(8, 5.5))
        if summary.get("sets"):
            sets = json.loads((result_dir / summary["sets"]).read_text()).get("sets", [])
            _draw_polygons(ax, sets)
        # Trajectories in black and grey tones with their own markers, apart from the sets'
        # colours; later runs drawn thinner so that a shared start stays visible.
        styles = [("k", "o"), ("0.45", "s"), ("tab:red", "^"), ("tab:blue", "v"), ("0.7", "D")]
        for k, (run, tr) in enumerate(zip(runs, traces)):
            color, marker = styles[k % len(styles)]
            ax.plot(tr["x1"], tr["x2"], "-", color=color, marker=marker, ms=4 - 0.5 * min(k, 4),
                    lw=1.6 - 0.3 * min(k, 4), label=f"x(k), {run['name']}")
        ax.plot(traces[0]["x1"][:1], traces[0]["x2"][:1], "k*", ms=10, label="x(0)")
        ax.set_xlabel("x1")
        ax.set_ylabel("x2")
        ax.grid(alpha=0.3)
        ax.legend(loc="best", fontsize=7, ncol=2)
        ax.set_title(f"{name}: phase plane")
        written += _save(fig, result_dir, "phase")
    return written


GENERIC_KINDS = {"closed_loop": plot_closed_loop, "comparison": plot_comparison,
                 "sets": plot_sets, "plan": plot_plan}


def figure_makers(errors=None):
    """kind -> function, from trackmpc.figures.* (KINDS) and the generic makers above."""
    from . import figures

    kinds = dict(GENERIC_KINDS)
    for info in pkgutil.iter_modules(figures.__path__):
        try:
            module = importlib.import_module(f"{figures.__name__}.{info.name}")
        except Exception:  # a broken figure module must not stop the others
            if errors is not None:
                errors.append(f"trackmpc.figures.{info.name}: import failed\n"
                              + traceback.format_exc())
            continue
        kinds.update(getattr(module, "KINDS", {}))
    return kinds


def plot_tree(root, out=sys.stdout, err=sys.stderr):
    """Draws every result under root; returns (paths written, number of failures)."""
    errors = []
    kinds = figure_makers(errors)
    for e in errors:
        print(e, file=err)
    written, failures = [], len(errors)
    summaries = sorted(pathlib.Path(root).rglob("summary.json"))
    # A bar on a terminal (drawing the figures of a whole out/ takes a minute); nothing on a pipe.
    bar = _progress_bar(summaries, err)

    def say(text, file):
        if bar is summaries:
            print(text, file=file)
        else:
            bar.write(str(text), file=file)  # above the bar

    for summary_path in bar:
        result_dir = summary_path.parent
        try:
            summary = json.loads(summary_path.read_text())
        except (OSError, ValueError) as e:
            say(f"{summary_path}: cannot read: {e}", err)
            failures += 1
            continue
        kind = summary.get("kind")
        maker = kinds.get(kind)
        if maker is None:
            say(f"{summary_path}: no figure maker for kind {kind!r} "
                f"(known: {', '.join(sorted(kinds))})", err)
            failures += 1
            continue
        try:
            paths = maker(result_dir, summary) or []
        except Exception:
            say(f"{summary_path}: figure maker for {kind!r} failed\n{traceback.format_exc()}", err)
            failures += 1
            continue
        for p in paths:
            say(p, out)
        written += list(paths)
    if bar is not summaries:
        bar.close()
    return written, failures


def _progress_bar(items, err):
    """tqdm over items on stderr when it is a terminal (issue 16: the plotter was silent for a
    minute); items themselves otherwise."""
    try:
        if not err.isatty():
            return items
        from tqdm import tqdm
    except (AttributeError, ValueError, ImportError):
        return items
    return tqdm(items, desc="plotting", unit="result", file=err, leave=False)


def main(argv=None):
    parser = argparse.ArgumentParser(
        prog="/usr/bin/python3 -m trackmpc.plot",
        description="Draw the figures of trackmpc results (every summary.json under DIR).",
        epilog="Example: trackmpc run examples/fig2_mpc_for_tracking.yaml --out out/fig2 && "
               "/usr/bin/python3 -m trackmpc.plot out")
    parser.add_argument("dirs", nargs="+", metavar="DIR", help="result directories")
    args = parser.parse_args(argv)
    failures = 0
    for d in args.dirs:
        if not os.path.isdir(d):
            print(f"{d}: not a directory", file=sys.stderr)
            return 2
        written, f = plot_tree(d)
        failures += f
        if not written and not f:
            # Nothing to draw is an error, not a silent success (a mistyped or empty folder).
            print(f"{d}: no trackmpc results (no summary.json below it)", file=sys.stderr)
            failures += 1
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
