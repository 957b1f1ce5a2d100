"""Figures of the motion-primitive replanning demo (kind "replanning").

3-D executed path with the moving goal and the obstacle, and the thrust, body-rate, speed and
candidate-count profiles against their limits.
"""
import os

import numpy as np


def _box_edges(lower, upper):
    lo, hi = np.asarray(lower, float), np.asarray(upper, float)
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                        for z in (lo[2], hi[2])])
    edges = []
    for i in range(8):
        for j in range(i + 1, 8):
            if np.sum(corners[i] != corners[j]) == 1:
                edges.append((corners[i], corners[j]))
    return edges


def replanning(result_dir, summary):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    traj = np.genfromtxt(os.path.join(result_dir, "trajectory.csv"), delimiter=",", names=True)
    calls = np.genfromtxt(os.path.join(result_dir, "replans.csv"), delimiter=",", names=True,
                          dtype=None, encoding="utf-8")
    lim = summary["limits"]
    t_stop = summary.get("t_stop_s", None)
    written = []

    fig = plt.figure(figsize=(14, 7))
    ax = fig.add_axes([0.0, 0.05, 0.5, 0.9], projection="3d")
    chase = traj["stopping"] == 0
    ax.plot(traj["x"][chase], traj["y"][chase], traj["z"][chase], "C0", label="executed (chase)")
    ax.plot(traj["x"][~chase], traj["y"][~chase], traj["z"][~chase], "C3",
            label="executed (emergency stop)")
    ax.plot(traj["goal_x"][chase], traj["goal_y"][chase], traj["goal_z"][chase], "k:", lw=1,
            label="moving goal")
    ax.scatter([traj["x"][0]], [traj["y"][0]], [traj["z"][0]], c="C2", label="start")
    for ob in summary.get("obstacles", []):
        for a, b in _box_edges(ob["lower"], ob["upper"]):
            ax.plot(*zip(a, b), color="0.4", lw=1)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title("replanning at %.0f Hz" % (1.0 / summary["control_period_s"]))
    ax.legend(loc="upper left", fontsize=8)

    t = traj["t"]
    panels = [
        ("thrust", "thrust f [m/s²]", [lim["f_min"], lim["f_max"]]),
        ("rate", "|ω_xy| [rad/s]", [lim["omega_max"]]),
        ("speed", "speed [m/s]", [lim["v_max"]] if lim.get("v_max", 0) > 0 else []),
    ]
    for i, (key, label, limits) in enumerate(panels):
        a = fig.add_axes([0.58, 0.77 - 0.23 * i, 0.4, 0.19])
        a.plot(t, traj[key], "C0", lw=1)
        for L in limits:
            a.axhline(L, color="C3", ls="--", lw=1)
        if t_stop is not None:
            a.axvline(t_stop, color="0.5", ls=":", lw=1)
        a.set_ylabel(label, fontsize=8)
        a.tick_params(labelsize=8)
    a = fig.add_axes([0.58, 0.08, 0.4, 0.19])
    a.plot(calls["t"], calls["tested"], "C7", lw=1, label="tested")
    a.plot(calls["t"], calls["feasible"], "C2", lw=1, label="feasible")
    a.set_ylabel("candidates", fontsize=8)
    a.set_xlabel("t [s]", fontsize=8)
    a.tick_params(labelsize=8)
    a.legend(fontsize=7, loc="upper right")
    for ext in ("png", "svg"):
        path = os.path.join(result_dir, "replanning." + ext)
        fig.savefig(path, dpi=120)
        written.append(path)
    plt.close(fig)
    return written


KINDS = {"replanning": replanning}
