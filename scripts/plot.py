#!/usr/bin/python3
"""Figures from ddpd output folders (matplotlib; Debian's python3-matplotlib).

  plot.py DIR [DIR ...]
      For each `ddpd solve` folder (trajectory.csv): states.png, controls.png, cost.png.
      For each `ddpd simulate` folder (samples.csv): samples.png (up to --traces sampled
      trajectories over the nominal one) and stats.png (mean +- standard error bands).
      Figures are written into the folder itself.

  plot.py --overlay DIR[=LABEL] DIR[=LABEL] ... --out FILE.png [--title TEXT]
      States and controls of several runs on shared axes (a simulate folder contributes its
      first sample), e.g. classic DDP's control on the delayed plant next to Delayed DDP's.

  plot.py --pendulum NETWORK_SOLVE CLASSIC_SOLVE OPEN_LOOP_SIM FEEDBACK_SIM --out FILE.png
      The paper's figure "pend": the control of Delayed DDP on the network vs classic DDP on the
      true pendulum; the network's response (angle from its visible states); the true pendulum
      under the network's control without and with the current-position feedback gains.
"""

import argparse
import csv
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read_csv(path):
    """Columns of a CSV with a header, as lists of floats (empty cells become None)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    columns = {name: [] for name in header}
    for row in body:
        for name, cell in zip(header, row):
            columns[name].append(float(cell) if cell != "" else None)
    return columns


def names(columns, prefix):
    """x1, x2, ... present in the columns, in order."""
    found, index = [], 1
    while f"{prefix}{index}" in columns:
        found.append(f"{prefix}{index}")
        index += 1
    return found


def grid(count):
    cols = 2 if count > 1 else 1
    rows = math.ceil(count / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(5.5 * cols, 2.8 * rows), squeeze=False, sharex=True)
    flat = [a for row in axes for a in row]
    for extra in flat[count:]:
        extra.set_visible(False)
    return fig, flat[:count]


def finish(fig, path, title=None):
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    add_to_manifest(path)
    print(f"plot.py: wrote {path}")


MANIFEST_HEADER = "ddpd output manifest 1"


def add_to_manifest(path):
    """A figure written into a ddpd result folder goes on its .ddpd-manifest, so that the next
    ddpd run writing there may replace the folder with it (README "Outputs")."""
    manifest = os.path.join(os.path.dirname(os.path.abspath(path)), ".ddpd-manifest")
    if not os.path.isfile(manifest) or os.path.islink(manifest):
        return
    with open(manifest, encoding="utf-8") as f:
        lines = f.read().splitlines()
    name = os.path.basename(path)
    if lines and lines[0] == MANIFEST_HEADER and name not in lines[1:]:
        with open(manifest, "a", encoding="utf-8") as f:
            f.write(name + "\n")


def without_none(t, y):
    pairs = [(a, b) for a, b in zip(t, y) if b is not None]
    return [p[0] for p in pairs], [p[1] for p in pairs]


def plot_solve(folder, title):
    traj = read_csv(os.path.join(folder, "trajectory.csv"))
    label = title or os.path.basename(os.path.normpath(folder))
    states = names(traj, "x")
    fig, axes = grid(len(states))
    for ax, name in zip(axes, states):
        ax.plot(traj["t"], traj[name], color="tab:blue")
        ax.axhline(0.0, color="0.7", lw=0.8)
        ax.set_ylabel(name)
    for ax in axes[-2:]:
        ax.set_xlabel("t [s]")
    finish(fig, os.path.join(folder, "states.png"), f"{label}: states")

    controls = names(traj, "u")
    fig, axes = grid(len(controls))
    for ax, name in zip(axes, controls):
        t, u = without_none(traj["t"], traj[name])
        ax.step(t, u, where="post", color="tab:green")
        ax.set_ylabel(name)
        ax.set_xlabel("t [s]")
    finish(fig, os.path.join(folder, "controls.png"), f"{label}: controls")

    iterations = read_csv(os.path.join(folder, "iterations.csv"))
    fig, (linear, gap) = plt.subplots(1, 2, figsize=(11, 3.2))
    linear.plot(iterations["iteration"], iterations["cost"], "o-", ms=3)
    linear.set_xlabel("iteration")
    linear.set_ylabel("cost J")
    final = iterations["cost"][-1]
    diffs = [(i, c - final) for i, c in zip(iterations["iteration"], iterations["cost"]) if c - final > 0]
    if diffs:
        gap.semilogy([d[0] for d in diffs], [d[1] for d in diffs], "o-", ms=3, color="tab:red")
    gap.set_xlabel("iteration")
    gap.set_ylabel("J - J_final")
    finish(fig, os.path.join(folder, "cost.png"), f"{label}: cost per iteration")


def samples_by_id(samples):
    by_id = {}
    for index, sample in enumerate(samples["sample"]):
        by_id.setdefault(int(sample), []).append(index)
    return by_id


def plot_simulate(folder, title, traces):
    samples = read_csv(os.path.join(folder, "samples.csv"))
    stats = read_csv(os.path.join(folder, "stats.csv"))
    with open(os.path.join(folder, "summary.json")) as f:
        summary = json.load(f)
    label = title or os.path.basename(os.path.normpath(folder))
    detail = (f"sigma = {summary['noise']}, feedback = {json.dumps(summary['feedback'])}, "
              f"{summary['diverged']}/{summary['samples']} diverged")
    states = names(samples, "x")
    by_id = samples_by_id(samples)

    fig, axes = grid(len(states))
    for ax, name in zip(axes, states):
        for sample in sorted(by_id)[:traces]:
            rows = by_id[sample]
            t, y = without_none([samples["t"][r] for r in rows], [samples[name][r] for r in rows])
            ax.plot(t, y, color="tab:blue", lw=0.7, alpha=0.6)
        ax.plot(stats["t"], stats["nominal_" + name], color="tab:red", lw=1.5)
        ax.set_ylabel(name)
        lo, hi = min(stats["nominal_" + name]), max(stats["nominal_" + name])
        span = max(hi - lo, 0.05)
        ax.set_ylim(lo - 1.5 * span, hi + 1.5 * span)  # diverging samples would hide everything
    for ax in axes[-2:]:
        ax.set_xlabel("t [s]")
    finish(fig, os.path.join(folder, "samples.png"),
           f"{label}: nominal (red) and {min(traces, len(by_id))} samples (blue)\n{detail}")

    if stats["count"][0] and stats["count"][0] > 0:
        fig, axes = grid(len(states))
        for ax, name in zip(axes, states):
            mean, se = stats["mean_" + name], stats["se_" + name]
            ax.fill_between(stats["t"], [m - s for m, s in zip(mean, se)], [m + s for m, s in zip(mean, se)],
                            color="tab:blue", alpha=0.3, label="mean +- s.e.")
            ax.plot(stats["t"], mean, color="tab:blue", lw=1)
            ax.plot(stats["t"], stats["nominal_" + name], color="tab:red", lw=1, ls="--", label="nominal")
            ax.set_ylabel(name)
        axes[0].legend(fontsize=8)
        for ax in axes[-2:]:
            ax.set_xlabel("t [s]")
        finish(fig, os.path.join(folder, "stats.png"),
               f"{label}: mean and standard error over {int(stats['count'][0])} samples\n{detail}")


def first_run(folder):
    """(t, {x1: [...], u1: [...]}) of a solve folder or of sample 0 of a simulate folder."""
    if os.path.exists(os.path.join(folder, "trajectory.csv")):
        return read_csv(os.path.join(folder, "trajectory.csv"))
    samples = read_csv(os.path.join(folder, "samples.csv"))
    rows = samples_by_id(samples)[0]
    return {name: [values[r] for r in rows] for name, values in samples.items()}


def plot_overlay(specs, out, title):
    runs = []
    for spec in specs:
        folder, _, label = spec.partition("=")
        runs.append((label or os.path.basename(os.path.normpath(folder)), first_run(folder)))
    states, controls = names(runs[0][1], "x"), names(runs[0][1], "u")
    fig, axes = grid(len(states) + len(controls))
    for label, run in runs:
        for ax, name in zip(axes, states):
            ax.plot(run["t"], run[name], label=label)
            ax.set_ylabel(name)
        for ax, name in zip(axes[len(states):], controls):
            t, u = without_none(run["t"], run[name])
            ax.step(t, u, where="post", label=label)
            ax.set_ylabel(name)
    for ax in axes:
        ax.axhline(0.0, color="0.8", lw=0.8)
    for ax in axes[-2:]:
        ax.set_xlabel("t [s]")
    axes[0].legend(fontsize=8)
    finish(fig, out, title)


def angle_of(run):
    """theta over time: from the visible (scale sin, -cos) of a network, else the first state."""
    if "x3" in run:  # a network: x1, x2 are its visible coordinates
        theta = [math.atan2(a, -b) for a, b in zip(run["x1"], run["x2"])]
        unwrapped = [theta[0]]
        for t in theta[1:]:  # continuous through the upright crossing
            step = t - unwrapped[-1]
            unwrapped.append(unwrapped[-1] + step - 2 * math.pi * round(step / (2 * math.pi)))
        return unwrapped
    return run["x1"]


def plot_pendulum(folders, out, title):
    network, classic, open_loop, feedback = (first_run(f) for f in folders)
    fig, axes = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
    (controls, response), (plain, gained) = axes
    for run, label in ((network, "Delayed DDP on the network"), (classic, "classic DDP on the true pendulum")):
        t, u = without_none(run["t"], run["u1"])
        controls.step(t, u, where="post", label=label)
    controls.set_ylabel("u [rad/s^2]")
    controls.legend(fontsize=8)
    controls.set_title("control")
    panels = ((response, network, "network's response to its control"),
              (plain, open_loop, "true pendulum, network's control, no feedback"),
              (gained, feedback, "true pendulum, with current-position gains"))
    for ax, run, name in panels:
        theta = angle_of(run)
        ax.plot(run["t"], theta, color="tab:blue")
        ax.axhline(math.pi, color="tab:red", lw=1, label="upright")
        error = abs(math.degrees((theta[-1] - math.pi + math.pi) % (2 * math.pi) - math.pi))
        ax.set_title(f"{name}\nfinal error {error:.1f} deg", fontsize=9)
        ax.set_ylabel("theta [rad]")
    for ax in axes[1]:
        ax.set_xlabel("t [s]")
    finish(fig, out, title)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("folders", nargs="+", help="ddpd output folders (or DIR=LABEL with --overlay)")
    parser.add_argument("--overlay", action="store_true", help="overlay the runs into one figure (--out)")
    parser.add_argument("--pendulum", action="store_true", help="the four panels of the pendulum figure (--out)")
    parser.add_argument("--out", help="figure file for --overlay")
    parser.add_argument("--title", help="figure title")
    parser.add_argument("--traces", type=int, default=10, help="sampled trajectories drawn (default 10)")
    args = parser.parse_args()
    if args.pendulum:
        if not args.out or len(args.folders) != 4:
            parser.error("--pendulum needs 4 folders and --out FILE.png")
        plot_pendulum(args.folders, args.out, args.title)
        return 0
    if args.overlay:
        if not args.out:
            parser.error("--overlay needs --out FILE.png")
        plot_overlay(args.folders, args.out, args.title)
        return 0
    status = 0
    for folder in args.folders:
        if os.path.exists(os.path.join(folder, "trajectory.csv")):
            plot_solve(folder, args.title)
        elif os.path.exists(os.path.join(folder, "samples.csv")):
            plot_simulate(folder, args.title, args.traces)
        else:
            print(f"plot.py: {folder}: no trajectory.csv or samples.csv (is it a ddpd output folder?)",
                  file=sys.stderr)
            status = 2
    return status


if __name__ == "__main__":
    sys.exit(main())
