#!/usr/bin/env python3
"""Writes the full-state workload of bench_jerk_limited: random 3-DoF start and target states.

Each instance is one row ``i, cp_x, cp_y, cp_z, cv_x, ..., ca_z, tp_x, ..., ta_z`` (current and
target position, velocity, acceleration; the column names and order of
../shared/bench/traj/ruckig_R1_first1000.csv, without its duration column). Per axis and for
every instance the limits are those of that file: v in [-5, 5] m/s, |a| <= 10 m/s^2,
|j| <= 50 m/s^3. Positions are uniform in [-5, 5] m, velocities uniform in [-5, 5] m/s and
accelerations uniform in [-10, 10] m/s^2, all rounded to 1e-6; a draw is rejected (and redrawn)
unless its velocity stays within the limits while the acceleration is brought to zero at full
jerk (start: v + a|a|/(2 j_max); target, backwards in time: v - a|a|/(2 j_max)), i.e. the state
is inside the limits in the sense of include/trackmpc/multicopter/jerk_limited_state.hpp.

With --outside the start states are drawn instead with velocities uniform in [-10, 10] m/s and
accelerations uniform in [-20, 20] m/s^2 (twice the limits) and kept only if they are outside
the limits in that sense (the brake workload, bench/data/jerk_states_brake_seed1_1000.csv);
the targets are drawn as above.

Usage: gen_jerk_states.py [--seed 1] [--count 1000] [--outside]
                          [--out bench/data/jerk_states_seed1_1000.csv]
"""
import argparse

import numpy as np

V_MAX, A_MAX, J_MAX = 5.0, 10.0, 50.0


def draw_state(rng, sign):
    while True:
        p, v, a = np.round(rng.uniform([-5.0, -V_MAX, -A_MAX], [5.0, V_MAX, A_MAX]), 6)
        v_end = v + sign * a * abs(a) / (2.0 * J_MAX)
        if -V_MAX <= v_end <= V_MAX:
            return p, v, a


def draw_outside(rng):
    while True:
        p, v, a = np.round(rng.uniform([-5.0, -2 * V_MAX, -2 * A_MAX], [5.0, 2 * V_MAX, 2 * A_MAX]), 6)
        v_end = v + a * abs(a) / (2.0 * J_MAX)
        if abs(a) > A_MAX or abs(v) > V_MAX or abs(v_end) > V_MAX:
            return p, v, a


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--count", type=int, default=1000)
    parser.add_argument("--outside", action="store_true", help="start states outside the limits")
    parser.add_argument("--out", default=None)
    args = parser.parse_args()
    if args.out is None:
        kind = "jerk_states_brake" if args.outside else "jerk_states"
        args.out = f"bench/data/{kind}_seed{args.seed}_{args.count}.csv"
    rng = np.random.default_rng(args.seed)
    axes = "xyz"
    header = ["i"] + [f"{q}_{x}" for q in ("cp", "cv", "ca", "tp", "tv", "ta") for x in axes]
    with open(args.out, "w", encoding="ascii") as out:
        out.write(",".join(header) + "\n")
        for i in range(args.count):
            start = [draw_outside(rng) if args.outside else draw_state(rng, 1.0) for _ in axes]
            target = [draw_state(rng, -1.0) for _ in axes]
            row = [str(i)]
            for states in (start, target):
                for q in range(3):  # p of x, y, z, then v, then a
                    row += [f"{states[k][q]:.6f}" for k in range(3)]
            out.write(",".join(row) + "\n")


if __name__ == "__main__":
    main()
