#!/usr/bin/python3
# SPDX-License-Identifier: BSD-3-Clause
"""Figures from ddpd output folders (matplotlib; Debian's python3-matplotlib).

  plot.py DIR [DIR ...] [--hidden]
      For each `ddpd solve` folder (trajectory.csv): states.png, controls.png, cost.png.
      For each `ddpd simulate` folder (samples.csv): samples.png (up to --traces sampled
      trajectories over the nominal one), stats.png (mean +- one standard deviation over the
      samples that did not diverge, and how many samples are still running at each time) and
      controls.png (the applied closed-loop controls of the sampled runs).
      Figures are written into the folder itself. The configured cost target (cost.target, or
      the target angle of a pendulum_angle cost) is the grey reference line, read from
      result.json / summary.json. A network (model rnn) shows its visible states only;
      --hidden adds the hidden units. A folder that cannot be plotted is reported on stderr and
      the others are still plotted; the exit status is then 1.

  plot.py --sweep DIR [--out FILE.png]
      Final cost and iterations against the delay, from DIR/sweep.csv written by
      scripts/sweep_delay.sh (default figure DIR/sweep.png).

  plot.py --overlay DIR[=LABEL] DIR[=LABEL] ... --out FILE.png [--title TEXT]
      States and controls of several runs on shared axes (a simulate folder contributes its
      first sample), e.g. classic DDP's control on the delayed plant next to Delayed DDP's.

  plot.py --pendulum NETWORK_SOLVE CLASSIC_SOLVE OPEN_LOOP_SIM FEEDBACK_SIM --out FILE.png
      The paper's figure "pend": the control of Delayed DDP on the network vs classic DDP on the
      true pendulum; the network's response (angle from its visible states); the true pendulum
      under the network's control without and with the current-position feedback gains.

  plot.py --cartpole NETWORK_SOLVE CLASSIC_SOLVE OPEN_LOOP_SIM FEEDBACK_SIM --out FILE.png
      The same for the cart-pole (scripts/reproduce_cartpole.sh): pole angle and cart position
      of the network (from its visible (ps x, s sin theta, -s cos theta)) and of the true
      cart-pole (states x, theta).
"""

import argparse
import csv
import json
import math
import os
import sys
import textwrap

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402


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


def state_control_columns(folder, columns):
    """The state and the control columns, in order, of a folder's trajectory.csv (i,t,...) or
    samples.csv (sample,i,t,...): an ode or discrete model names them itself (Tm, v), a built-in
    model x1..xn, u1..um. The states are counted from result.json's problem.state_dim (solve),
    stats.csv's mean_* columns (simulate) or the recorded config's model states (mpc)."""
    header = list(columns)
    lead = 3 if header[:1] == ["sample"] else 2
    n = None
    result = load_json(os.path.join(folder, "result.json"))
    if lead == 2 and result and "state_dim" in result.get("problem", {}):
        n = int(result["problem"]["state_dim"])
    elif lead == 3 and os.path.exists(os.path.join(folder, "stats.csv")):
        with open(os.path.join(folder, "stats.csv"), newline="") as f:
            n = sum(1 for name in next(csv.reader(f)) if name.startswith("mean_"))
    elif lead == 3:
        config = (load_json(os.path.join(folder, "summary.json")) or {}).get("config") or {}
        plant = (config.get("mpc", {}).get("plant", {}).get("model")
                 or config.get("simulation", {}).get("plant", {}).get("model") or config.get("model", {}))
        if "states" in plant:
            n = len(plant["states"])
    if n is None:
        n = len(names(columns, "x"))
    return header[lead:lead + n], header[lead + n:]


def grid(count):
    cols = 2 if count > 1 else 1
    rows = math.ceil(count / cols)
    # Constrained layout reserves room for the (multi-line) suptitle above the axes.
    fig, axes = plt.subplots(rows, cols, figsize=(5.5 * cols, 2.8 * rows + 0.6), squeeze=False, sharex=True,
                             layout="constrained")
    flat = [a for row in axes for a in row]
    for extra in flat[count:]:
        extra.set_visible(False)
    return fig, flat[:count]


# Tests set this to a list: finish() then appends (path, figure) and leaves the figure open, so
# that tests/scripts/check_plot.py can inspect what was drawn.
RECORD = None


def finish(fig, path, title=None):
    if title:
        # Wrapped to the figure's width (about 10 characters per inch at the default size), so
        # a long title is never cut off at the edges.
        width = max(40, int(fig.get_figwidth() * 10))
        fig.suptitle("\n".join(textwrap.fill(line, width) for line in title.split("\n")))
    if fig.get_layout_engine() is None:
        fig.tight_layout()
    fig.savefig(path, dpi=120)
    if RECORD is not None:
        RECORD.append((path, fig))
    else:
        plt.close(fig)
    add_to_manifest(path)
    print(f"plot.py: wrote {path}")


def load_json(path):
    if not os.path.exists(path):
        return None
    with open(path) as f:
        return json.load(f)


def shown_states(states, model, hidden):
    """The state columns to draw: a network's visible states only, unless hidden is set."""
    if model and model.get("type") == "rnn" and not hidden:
        return states[:int(model.get("visible_dim", len(states)))]
    return states


def reference_levels(config, model, n):
    """Per state index, the level the cost drives it to (None: no reference)."""
    levels = [None] * n
    if not config:
        return levels
    cost = config.get("cost", {})
    if cost.get("type", "quadratic") == "pendulum_angle":
        angle = cost.get("target_angle", math.pi)
        problem_type = config.get("model", {}).get("type")
        source = cost.get("angle_from") if model.get("type") == problem_type else None
        source = source or ("visible" if model.get("type") == "rnn" else "state")
        if source == "state" and n >= 1:
            levels[0] = angle
        elif source == "visible" and n >= 2:
            scale = model.get("observation", {}).get("scale", 1.0)
            levels[0], levels[1] = scale * math.sin(angle), -scale * math.cos(angle)
        return levels
    target = cost.get("target")
    if isinstance(target, list) and len(target) == n:
        return list(target)
    return [0.0] * n  # quadratic cost, default target x* = 0


def draw_reference(ax, level):
    if level is not None:
        ax.axhline(level, color="0.6", lw=0.9, ls=":", label="cost target")

MANIFEST_HEADER = "ddpd output manifest 1"


def add_to_manifest(path):
    """A figure written into a ddpd result folder goes on its .ddpd-manifest, so that the next
    ddpd run writing there may replace the folder with it (docs/outputs.md, "Output safety")."""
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


def plot_solve(folder, title, hidden=False):
    traj = read_csv(os.path.join(folder, "trajectory.csv"))
    result = load_json(os.path.join(folder, "result.json"))
    config = result["config"] if result else None
    # What the model derives (a network's visible_dim and observation) is in "problem".
    model = {**(config["model"] if config else {}), **((result or {}).get("problem") or {})}
    label = title or os.path.basename(os.path.normpath(folder))
    all_states, controls = state_control_columns(folder, traj)
    states = shown_states(all_states, model, hidden)
    levels = reference_levels(config, model, len(all_states))
    fig, axes = grid(len(states))
    for ax, name in zip(axes, states):
        ax.plot(traj["t"], traj[name], color="tab:blue")
        draw_reference(ax, levels[all_states.index(name)])
        ax.set_ylabel(name)
    for ax in axes[-2:]:
        ax.set_xlabel("t [s]")
    shown = "" if len(states) == len(all_states) else f" ({len(states)} visible of n = {len(all_states)}; --hidden for all)"
    target = "" if config else " (no result.json: no cost target drawn)"
    finish(fig, os.path.join(folder, "states.png"), f"{label}: states{shown}{target}")

    fig, axes = grid(len(controls))
    for ax, name in zip(axes, controls):
        t, u = without_none(traj["t"], traj[name])
        ax.step(t, u, where="post", color="tab:green")
        ax.set_ylabel(name)
        ax.set_xlabel("t [s]")
    finish(fig, os.path.join(folder, "controls.png"), f"{label}: controls")

    iterations = read_csv(os.path.join(folder, "iterations.csv"))
    fig, (linear, gap) = plt.subplots(1, 2, figsize=(11, 3.4), layout="constrained")
    linear.plot(iterations["iteration"], iterations["cost"], "o-", ms=3)
    linear.set_xlabel("iteration")
    linear.set_ylabel("cost J")
    final = iterations["cost"][-1]
    diffs = [(i, c - final) for i, c in zip(iterations["iteration"], iterations["cost"]) if c - final > 0]
    if diffs:
        gap.semilogy([d[0] for d in diffs], [d[1] for d in diffs], "o-", ms=3, color="tab:red")
    gap.set_xlabel("iteration")
    gap.set_ylabel("J - J_final")
    for ax in (linear, gap):
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))  # iterations are whole numbers
    finish(fig, os.path.join(folder, "cost.png"), f"{label}: cost per iteration")


def samples_by_id(samples):
    by_id = {}
    for index, sample in enumerate(samples["sample"]):
        by_id.setdefault(int(sample), []).append(index)
    return by_id


def nominal_controls(summary):
    """ubar_i of the simulated policy (its result.json, if it can still be found), else None."""
    path = summary.get("policy", {}).get("file")
    policy = load_json(path) if path else None
    if not policy or "trajectory" not in policy:
        return None
    return policy["trajectory"]["t"][:-1], list(zip(*policy["trajectory"]["u"]))


def plot_simulate(folder, title, traces, hidden=False):
    samples = read_csv(os.path.join(folder, "samples.csv"))
    stats = read_csv(os.path.join(folder, "stats.csv"))
    with open(os.path.join(folder, "summary.json")) as f:
        summary = json.load(f)
    config = summary.get("config")
    plant = (config or {}).get("simulation", {}).get("plant", {}).get("model") or (config or {}).get("model", {})
    label = title or os.path.basename(os.path.normpath(folder))
    detail = (f"sigma = {summary['noise']}, feedback = {json.dumps(summary['feedback'])}, "
              f"{summary['diverged']}/{summary['samples']} diverged")
    all_states, controls = state_control_columns(folder, samples)
    states = shown_states(all_states, plant, hidden)
    levels = reference_levels(config, plant, len(all_states))
    by_id = samples_by_id(samples)
    # A network policy on the pendulum has no nominal plant states: the nominal columns are empty.
    has_nominal = all(v is not None for name in states for v in stats.get("nominal_" + name, [None]))

    fig, axes = grid(len(states))
    for ax, name in zip(axes, states):
        drawn = []
        for sample in sorted(by_id)[:traces]:
            rows = by_id[sample]
            t, y = without_none([samples["t"][r] for r in rows], [samples[name][r] for r in rows])
            ax.plot(t, y, color="tab:blue", lw=0.7, alpha=0.6)
            drawn.extend(y)
        if has_nominal:
            ax.plot(stats["t"], stats["nominal_" + name], color="tab:red", lw=1.5)
            lo, hi = min(stats["nominal_" + name]), max(stats["nominal_" + name])
            span = max(hi - lo, 0.05)
            ax.set_ylim(lo - 1.5 * span, hi + 1.5 * span)  # diverging samples would hide everything
        draw_reference(ax, levels[all_states.index(name)])
        ax.set_ylabel(name)
    for ax in axes[-2:]:
        ax.set_xlabel("t [s]")
    what = "nominal (red) and " if has_nominal else "(no nominal plant states: policy observed through a map) "
    finish(fig, os.path.join(folder, "samples.png"),
           f"{label}: {what}{min(traces, len(by_id))} samples (blue)\n{detail}")

    nominal = nominal_controls(summary)
    fig, axes = grid(len(controls))
    for ax, name in zip(axes, controls):
        for sample in sorted(by_id)[:traces]:
            rows = by_id[sample]
            t, u = without_none([samples["t"][r] for r in rows], [samples[name][r] for r in rows])
            ax.step(t, u, where="post", color="tab:green", lw=0.7, alpha=0.6)
        if nominal:
            ax.step(nominal[0], nominal[1][controls.index(name)], where="post", color="tab:red", lw=1.2,
                    label="policy's ubar")
            ax.legend(fontsize=8)
        ax.set_ylabel(name + " applied")
    for ax in axes[-2:]:
        ax.set_xlabel("t [s]")
    finish(fig, os.path.join(folder, "controls.png"),
           f"{label}: applied closed-loop controls, {min(traces, len(by_id))} samples\n{detail}")

    survivors = [0] * len(stats["t"])  # samples still running at step i (a diverged one stops)
    for rows in by_id.values():
        for r in rows:
            i = int(samples["i"][r])
            if samples[all_states[0]][r] is not None:
                survivors[i] += 1
    count = int(stats["count"][0]) if stats["count"] and stats["count"][0] else 0
    if count == 0:
        print(f"plot.py: {folder}: every sample diverged: no stats.png", file=sys.stderr)
        return
    some_diverged = summary["diverged"] > 0
    fig, axes = grid(len(states) + (1 if some_diverged else 0))
    for ax, name in zip(axes, states):
        mean, std = stats["mean_" + name], stats["std_" + name]
        ax.fill_between(stats["t"], [m - s for m, s in zip(mean, std)], [m + s for m, s in zip(mean, std)],
                        color="tab:blue", alpha=0.3, label="mean +- 1 std")
        ax.plot(stats["t"], mean, color="tab:blue", lw=1)
        if has_nominal:
            ax.plot(stats["t"], stats["nominal_" + name], color="tab:red", lw=1, ls="--", label="nominal")
        draw_reference(ax, levels[all_states.index(name)])
        ax.set_ylabel(name)
    if some_diverged:
        ax = axes[-1]
        ax.step(stats["t"], survivors, where="post", color="tab:purple")
        ax.set_ylim(0, summary["samples"] * 1.05)
        ax.set_ylabel("samples running")
        ax.yaxis.set_major_locator(MaxNLocator(integer=True))
    axes[0].legend(fontsize=8)
    for ax in axes[-2:]:
        ax.set_xlabel("t [s]")
    over = (f"the {count} of {summary['samples']} samples that never diverged (last panel: samples still "
            "running)" if some_diverged else f"{count} samples")
    finish(fig, os.path.join(folder, "stats.png"), f"{label}: mean +- one standard deviation over {over}\n{detail}")


def plot_sweep(folder, out):
    """Final cost and iterations against the delay, from scripts/sweep_delay.sh's sweep.csv."""
    sweep = os.path.join(folder, "sweep.csv")
    with open(sweep, newline="") as f:
        rows = sorted(csv.DictReader(f), key=lambda r: float(r["delay"]))
    if not rows:
        raise ValueError(f"{sweep} has no solved delay")
    delay = [float(r["delay"]) for r in rows]
    cost = [float(r["final_cost"]) for r in rows]
    iterations = [int(r["iterations"]) for r in rows]
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 3.6), layout="constrained")
    left.plot(delay, cost, "o-", color="tab:blue")
    for d, c, r in zip(delay, cost, rows):
        if r["status"] != "converged":
            left.plot(d, c, "x", color="tab:red", ms=9)
            left.annotate(r["status"], (d, c), textcoords="offset points", xytext=(4, 4), fontsize=7, color="tab:red")
    left.set_xlabel("delay tau [s]")
    left.set_ylabel("final cost J")
    right.bar(delay, iterations, width=0.6 * (min(b - a for a, b in zip(delay, delay[1:])) if len(delay) > 1 else 1))
    right.set_xlabel("delay tau [s]")
    right.set_ylabel("iterations")
    right.yaxis.set_major_locator(MaxNLocator(integer=True))
    finish(fig, out or os.path.join(folder, "sweep.png"),
           f"{os.path.basename(os.path.normpath(folder))}: final cost vs delay ({len(rows)} delays; x: not converged)")


def first_run(folder):
    """{t: [...], x1: [...], u1: [...]} of a solve folder or of sample 0 of a simulate folder (the
    columns in the CSV's order)."""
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
    states, controls = state_control_columns(specs[0].partition("=")[0], runs[0][1])
    fig, axes = grid(len(states) + len(controls))
    for label, run in runs:
        for ax, name in zip(axes, states):
            ax.plot(run["t"], run[name], label=label)
            ax.set_ylabel(name)
        for ax, name in zip(axes[len(states):], controls):
            t, u = without_none(run["t"], run[name])
            ax.step(t, u, where="post", label=label)
            ax.set_ylabel(name)
    # States: the first run's configured cost target; controls: 0 (R penalises u itself).
    first = specs[0].partition("=")[0]
    saved = load_json(os.path.join(first, "result.json")) or load_json(os.path.join(first, "summary.json")) or {}
    config = saved.get("config")
    levels = reference_levels(config, (config or {}).get("model", {}), len(states))
    for ax, level in zip(axes, levels + [0.0] * len(controls)):
        if level is not None:
            ax.axhline(level, color="0.7", lw=0.8, ls=":")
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


def unwrap(theta):
    out = [theta[0]]
    for t in theta[1:]:
        step = t - out[-1]
        out.append(out[-1] + step - 2 * math.pi * round(step / (2 * math.pi)))
    return out


def cartpole_of(run, position_scale):
    """(theta, cart position) over time: a network's from its visible states, else x2, x1."""
    if "x5" in run:  # a network: x1..x3 are (ps x, s sin theta, -s cos theta)
        theta = unwrap([math.atan2(a, -b) for a, b in zip(run["x2"], run["x3"])])
        return theta, [v / position_scale for v in run["x1"]]
    return run["x2"], run["x1"]


def network_position_scale(folder):
    problem = load_json(os.path.join(folder, "result.json"))["problem"]
    return problem["observation"]["plant"]["position_scale"]


def plot_cartpole(folders, out, title):
    scale = network_position_scale(folders[0])
    network, classic, open_loop, feedback = (first_run(f) for f in folders)
    fig, axes = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
    (controls, response), (plain, gained) = axes
    for run, label in ((network, "Delayed DDP on the network"), (classic, "classic DDP on the true cart-pole")):
        t, u = without_none(run["t"], run["u1"])
        controls.step(t, u, where="post", label=label)
    controls.set_ylabel("u [N]")
    controls.legend(fontsize=8)
    controls.set_title("control")
    panels = ((response, network, "network's response to its control"),
              (plain, open_loop, "true cart-pole, network's control, no feedback"),
              (gained, feedback, "true cart-pole, with current-position gains"))
    for ax, run, name in panels:
        theta, position = cartpole_of(run, scale)
        ax.plot(run["t"][:len(theta)], theta, color="tab:blue", label="theta [rad]")
        ax.plot(run["t"][:len(position)], position, color="tab:green", label="cart x [m]")
        ax.axhline(math.pi, color="tab:red", lw=1, label="upright")
        ax.axhline(0, color="grey", lw=0.5)
        error = abs(math.degrees((theta[-1] - math.pi + math.pi) % (2 * math.pi) - math.pi))
        ax.set_title(f"{name}\nfinal error {error:.1f} deg, cart at {position[-1]:+.2f} m", fontsize=9)
        ax.legend(fontsize=7, loc="lower right")
    for ax in axes[1]:
        ax.set_xlabel("t [s]")
    finish(fig, out, title)


def plot_folder(folder, args):
    if os.path.exists(os.path.join(folder, "trajectory.csv")):
        plot_solve(folder, args.title, args.hidden)
    elif os.path.exists(os.path.join(folder, "samples.csv")):
        plot_simulate(folder, args.title, args.traces, args.hidden)
    else:
        raise ValueError("no trajectory.csv or samples.csv (is it a ddpd output folder?)")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("folders", nargs="+", help="ddpd output folders (or DIR=LABEL with --overlay)")
    parser.add_argument("--overlay", action="store_true", help="overlay the runs into one figure (--out)")
    parser.add_argument("--pendulum", action="store_true", help="the four panels of the pendulum figure (--out)")
    parser.add_argument("--cartpole", action="store_true", help="the four panels of the cart-pole figure (--out)")
    parser.add_argument("--sweep", action="store_true", help="cost vs delay of a sweep_delay.sh folder")
    parser.add_argument("--out", help="figure file for --overlay, --pendulum and --sweep")
    parser.add_argument("--title", help="figure title")
    parser.add_argument("--traces", type=int, default=10, help="sampled trajectories drawn (default 10)")
    parser.add_argument("--hidden", action="store_true", help="also plot a network's hidden units")
    args = parser.parse_args()
    if args.pendulum:
        if not args.out or len(args.folders) != 4:
            parser.error("--pendulum needs 4 folders and --out FILE.png")
        plot_pendulum(args.folders, args.out, args.title)
        return 0
    if args.cartpole:
        if not args.out or len(args.folders) != 4:
            parser.error("--cartpole needs 4 folders and --out FILE.png")
        plot_cartpole(args.folders, args.out, args.title)
        return 0
    if args.overlay:
        if not args.out:
            parser.error("--overlay needs --out FILE.png")
        plot_overlay(args.folders, args.out, args.title)
        return 0
    if args.sweep:
        if len(args.folders) != 1:
            parser.error("--sweep needs one folder (holding sweep.csv)")
        plot_sweep(args.folders[0], args.out)
        return 0
    failed = []
    for folder in args.folders:
        try:
            plot_folder(folder, args)
        except Exception as e:  # noqa: BLE001 -- report it and go on with the other folders
            plt.close("all")
            print(f"plot.py: {folder}: cannot plot: {type(e).__name__}: {e}", file=sys.stderr)
            failed.append(folder)
    if failed:
        print(f"plot.py: plotted {len(args.folders) - len(failed)} of {len(args.folders)} folders; "
              f"could not plot: {' '.join(failed)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
