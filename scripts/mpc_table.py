#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""Prints the comparison tables of scripts/mpc_cstr.sh and scripts/mpc_pendulum.sh from the
summary.json / samples.csv files of ddpd simulate and ddpd mpc runs.

Usage: mpc_table.py cstr LABEL=DIR ...      mean cost, final-state error, diverged
       mpc_table.py angle LABEL=DIR ...     final angle from upright (deg): mean, std, max
The angle of a simulate run is read from its samples.csv (theta = the first state, the column
after sample,i,t, at each sample's last row, |theta - pi| wrapped); an mpc run has it in
summary.json and is cross-checked the same way.
"""
import csv
import json
import math
import statistics
import sys


def final_angles(directory):
    last = {}
    with open(f"{directory}/samples.csv") as f:
        rows = csv.reader(f)
        next(rows)  # sample,i,t, then the states (x1 or the model's own name), then the controls
        for row in rows:
            last[row[0]] = row
    return [abs(math.remainder(float(r[3]) - math.pi, 2 * math.pi)) * 180 / math.pi
            for r in last.values() if r[3]]


def fmt(x, spec=".4g"):
    return "n/a" if x is None else format(x, spec)


def main():
    mode, runs = sys.argv[1], [a.split("=", 1) for a in sys.argv[2:]]
    if mode == "cstr":
        print(f"{'run':<34} {'mean cost':>10} {'median':>10} {'final-state err':>16} {'diverged':>9}")
        for label, d in runs:
            s = json.load(open(f"{d}/summary.json"))
            print(f"{label:<34} {fmt(s['cost']['mean']):>10} {fmt(s['cost']['median']):>10} "
                  f"{fmt(s['final_state_error']['mean']):>16} {s['diverged']:>4}/{s['samples']}")
    else:
        print(f"{'run':<44} {'mean deg':>9} {'std':>7} {'max':>7}  samples")
        for label, d in runs:
            a = final_angles(d)
            s = json.load(open(f"{d}/summary.json"))
            if "final_angle_error_deg" in s:  # mpc: the summary's own numbers must agree
                assert abs(s["final_angle_error_deg"]["max"] - max(a)) < 1e-9, d
            std = statistics.stdev(a) if len(a) > 1 else 0.0
            print(f"{label:<44} {statistics.mean(a):>9.2f} {std:>7.2f} {max(a):>7.2f}  {len(a)}")


if __name__ == "__main__":
    main()
