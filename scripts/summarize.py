#!/usr/bin/python3
# SPDX-License-Identifier: BSD-3-Clause
"""One line per ddpd output folder, read from its result.json (solve) or summary.json (simulate).

  summarize.py DIR [DIR ...]            a readable table
  summarize.py --sweep DIR [DIR ...]    CSV: delay,k,final_cost,iterations,status,solve_time_s
"""

import json
import os
import sys


def load(folder, name):
    path = os.path.join(folder, name)
    if not os.path.exists(path):
        return None
    with open(path) as f:
        return json.load(f)


def main(argv):
    sweep = "--sweep" in argv
    folders = [a for a in argv if a != "--sweep"]
    if not folders:
        print(__doc__, file=sys.stderr)
        return 2
    if sweep:
        print("delay,k,final_cost,iterations,status,solve_time_s")
    for folder in folders:
        result, summary = load(folder, "result.json"), load(folder, "summary.json")
        if sweep:
            if result is None:
                print(f"summarize.py: {folder}: no result.json", file=sys.stderr)
                continue
            s, model = result["summary"], result["problem"]
            print(f"{model['delay']!r},{model['delay_steps']},{s['final_cost']!r},{s['iterations']},"
                  f"{s['status']},{'' if s['solve_time_s'] is None else repr(s['solve_time_s'])}")
        elif result is not None:
            s = result["summary"]
            print(f"{folder}: solve, {s['status']} ({s['termination_reason']}), {s['iterations']} iterations, "
                  f"J = {s['final_cost']:.12g} (initial {s['initial_cost']:.12g})")
        elif summary is not None:
            cost, err = summary["cost"], summary["final_state_error"]
            fmt = lambda v: "n/a" if v is None else f"{v:.6g}"
            print(f"{folder}: simulate, {summary['samples']} samples, sigma = {summary['noise']}, "
                  f"feedback = {json.dumps(summary['feedback'])}: {summary['diverged']} diverged, "
                  f"cost mean {fmt(cost['mean'])} (median {fmt(cost['median'])}), "
                  f"final-state error mean {fmt(err['mean'])} (max {fmt(err['max'])})")
        else:
            print(f"summarize.py: {folder}: not a ddpd output folder", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
