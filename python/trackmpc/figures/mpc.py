"""Figures of the tracking-MPC demos (kinds "fig1" and "fig2"), drawn like the seed's Fig. 1,
Fig. 2a (phase plane, x1 in [-6, 6], x2 in [-3, 3]) and Fig. 2b (time series).
"""
import csv
import os

import numpy as np


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _polygon(ax, vertices, **kw):
    v = np.asarray(vertices, float)
    if v.size == 0:
        return
    v = np.vstack([v, v[:1]])
    fill = kw.pop("fill", None)
    label = kw.pop("label", None)
    if fill is not None:
        ax.fill(v[:, 0], v[:, 1], color=fill, alpha=kw.pop("alpha", 0.25), lw=0)
    ax.plot(v[:, 0], v[:, 1], label=label, **kw)


def _phase_axes(ax, title):
    ax.set_xlim(-6, 6)
    ax.set_ylim(-3, 3)
    ax.set_xlabel("$x_1$")
    ax.set_ylabel("$x_2$")
    ax.set_title(title)
    ax.grid(True, lw=0.3)


def _save(fig, result_dir, name):
    paths = []
    for ext in ("png", "svg"):
        path = os.path.join(result_dir, name + "." + ext)
        fig.savefig(path, dpi=150, bbox_inches="tight")
        paths.append(path)
    return paths


def fig1(result_dir, summary):
    plt = _plt()
    s = summary["sets"]
    fig, ax = plt.subplots(figsize=(8, 4.6))
    _polygon(ax, s["X_10(r2)"], color="C2", lw=1.2, fill="C2", alpha=0.08,
             label="$X_{10}(r_2)$")
    _polygon(ax, s["X_3(r1)"], color="C0", lw=1.5, fill="C0", label="$X_3(r_1)$")
    _polygon(ax, s["X_3(r2)"], color="C3", lw=1.5, fill="C3", label="$X_3(r_2)$")
    _polygon(ax, s["X_f(r1)"], color="C0", ls="--", lw=1.0, label="$X_f(r_1)$")
    _polygon(ax, s["X_f(r2)"], color="C3", ls="--", lw=1.0, label="$X_f(r_2)$")
    traj = np.asarray(summary["trajectory_r1"], float)
    ax.plot(traj[:, 0], traj[:, 1], "k.-", ms=3, lw=0.8, label="closed loop, $r = r_1$")
    x0 = summary["x0"]
    ax.plot([x0[0]], [x0[1]], "ko", ms=5)
    ax.annotate("$x(0)$", (x0[0], x0[1]), textcoords="offset points", xytext=(6, -10))
    for key, name in (("x_r1", "$x_{r_1}$"), ("x_r2", "$x_{r_2}$")):
        p = summary[key]
        ax.plot([p[0]], [p[1]], "k+", ms=8)
        ax.annotate(name, (p[0], p[1]), textcoords="offset points", xytext=(4, 6))
    _phase_axes(ax, "Tracking MPC (6): $X_3(r_1)$, $X_3(r_2)$ disjoint; $x(0) \\in X_{10}(r_2)$")
    ax.legend(loc="upper left", fontsize=8, ncol=2)
    paths = _save(fig, result_dir, "fig1")
    plt.close(fig)
    return paths


def _read_series(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    keys = [k for k in rows[0].keys() if k != "status"]
    return {k: np.array([float(r[k]) for r in rows]) for k in keys}


def fig2(result_dir, summary):
    plt = _plt()
    s = summary["sets"]
    written = []
    fig, ax = plt.subplots(figsize=(8, 4.6))
    _polygon(ax, s["X_3^t"], color="C2", lw=1.5, fill="C2", alpha=0.10, label="$X_3^t$")
    _polygon(ax, s["X_3(r1)"], color="C0", lw=1.0, fill="C0", alpha=0.2, label="$X_3(r_1)$")
    _polygon(ax, s["X_3(r2)"], color="C3", lw=1.0, fill="C3", alpha=0.2, label="$X_3(r_2)$")
    _polygon(ax, s["Proj_x Gamma"], color="C4", ls="--", lw=1.0,
             label="$\\mathrm{Proj}_x\\,\\Gamma$")
    _polygon(ax, s["Proj_x Z_s"], color="m", lw=1.0, fill="m", alpha=0.5,
             label="$\\mathrm{Proj}_x\\,\\mathcal{Z}_s$")
    traj = np.asarray(summary["trajectory"], float)
    ax.plot(traj[:, 0], traj[:, 1], "k.-", ms=3, lw=0.8, label="closed loop")
    x0 = summary["x0"]
    ax.plot([x0[0]], [x0[1]], "ko", ms=5)
    ax.annotate("$x(0)$", (x0[0], x0[1]), textcoords="offset points", xytext=(6, -10))
    _phase_axes(ax, "MPC for tracking (8), N = 3")
    ax.legend(loc="upper left", fontsize=8, ncol=2)
    written += _save(fig, result_dir, "fig2a")
    plt.close(fig)

    ts = _read_series(os.path.join(result_dir, "timeseries.csv"))
    fig, ax = plt.subplots(figsize=(8, 3.6))
    ax.step(ts["k"], ts["r"], "k--", where="post", lw=1.0, label="$r$")
    ax.plot(ts["k"], ts["y"], "C0.-", ms=3, lw=1.0, label="$y$")
    ax.plot(ts["k"], ts["r_a"], "C3.-", ms=3, lw=1.0, label="$r^a = y_s$")
    ax.set_xlabel("$k$")
    ax.set_ylabel("output")
    ax.set_title("Reference, output and artificial reference")
    ax.grid(True, lw=0.3)
    ax.legend(fontsize=8)
    written += _save(fig, result_dir, "fig2b")
    plt.close(fig)
    return written


KINDS = {"fig1": fig1, "fig2": fig2}
