"""Figures of the multicopter waypoint trajectories (demo kind "waypoints").

``waypoints``: the 3-D path through its waypoints coloured by speed, and the thrust and
body-rate profiles against the vehicle's limits.
"""
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def _read_csv(path):
    return np.genfromtxt(path, delimiter=",", names=True, dtype=None, encoding="utf-8")


def plot_waypoints(result_dir, summary):
    result_dir = pathlib.Path(result_dir)
    path = _read_csv(result_dir / "path.csv")
    wp = _read_csv(result_dir / "waypoints.csv")
    veh = summary["vehicle"]
    written = []

    fig = plt.figure(figsize=(7, 6))
    ax = fig.add_subplot(111, projection="3d")
    pts = ax.scatter(path["x"], path["y"], path["z"], c=path["speed"], cmap="viridis", s=3)
    ax.plot(path["x"], path["y"], path["z"], color="0.6", lw=0.5)
    ax.scatter(wp["x"], wp["y"], wp["z"], color="tab:red", s=40, marker="o", label="waypoints")
    for row in np.atleast_1d(wp):
        ax.text(row["x"], row["y"], row["z"] + 0.15, str(int(row["i"])), fontsize=8)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title("Minimum-snap trajectory, allocated and scaled to the limits")
    fig.colorbar(pts, ax=ax, shrink=0.6, label="speed [m/s]")
    ax.legend(loc="upper left")
    for ext in ("png", "svg"):
        out = result_dir / f"waypoints_path.{ext}"
        fig.savefig(out, dpi=130)
        written.append(str(out))
    plt.close(fig)

    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    t = path["t"]
    axes[0].plot(t, path["thrust"], color="tab:blue", label="thrust f")
    axes[0].axhline(veh["f_max"], color="tab:red", ls="--", label="f_max")
    axes[0].axhline(veh["f_min"], color="tab:orange", ls="--", label="f_min")
    axes[0].set_ylabel("f [m/s²]")
    axes[0].legend(loc="upper right", fontsize=8)
    axes[1].plot(t, path["tilt_rate"], color="tab:green", label="|(p, q)|")
    axes[1].axhline(veh["omega_max"], color="tab:red", ls="--", label="omega_max")
    axes[1].set_ylabel("tilt rate [rad/s]")
    axes[1].legend(loc="upper right", fontsize=8)
    for name, colour in (("p", "tab:blue"), ("q", "tab:orange"), ("r", "tab:green")):
        axes[2].plot(t, path[name], color=colour, label=name)
    axes[2].set_ylabel("body rates [rad/s]")
    axes[2].set_xlabel("t [s]")
    axes[2].legend(loc="upper right", fontsize=8)
    for knot in np.atleast_1d(wp["t"]):
        for a in axes:
            a.axvline(knot, color="0.85", lw=0.6, zorder=0)
    fig.suptitle(f"Profiles after time scaling k = {summary['scaling']['factor']:.3f}")
    fig.tight_layout()
    for ext in ("png", "svg"):
        out = result_dir / f"waypoints_profiles.{ext}"
        fig.savefig(out, dpi=130)
        written.append(str(out))
    plt.close(fig)
    return written


KINDS = {"waypoints": plot_waypoints}
