#!/usr/bin/python3
# SPDX-License-Identifier: BSD-3-Clause
"""scripts/plot.py on real ddpd outputs : what is drawn, not only
that a PNG exists. Usage: check_plot.py DDPD_BINARY SOURCE_DIR"""

import csv
import importlib.util
import json
import os
import subprocess
import sys
import tempfile

ddpd, source = sys.argv[1], sys.argv[2]
python = sys.executable
failures = []


def check(condition, what):
    print(("ok:   " if condition else "FAIL: ") + what)
    if not condition:
        failures.append(what)


def run(*args, cwd=None):
    done = subprocess.run([ddpd, *args], cwd=cwd, capture_output=True, text=True)
    if done.returncode != 0:
        sys.exit(f"ddpd {' '.join(args)} failed ({done.returncode}):\n{done.stderr}")


def config(name):
    return os.path.join(source, "configs", name)


spec = importlib.util.spec_from_file_location("plot", os.path.join(source, "scripts", "plot.py"))
plot = importlib.util.module_from_spec(spec)
spec.loader.exec_module(plot)

with tempfile.TemporaryDirectory() as tmp:
    T = lambda name: os.path.join(tmp, name)  # noqa: E731
    # The shipped network is read relative to the repository (configs use data/...).
    run("solve", config("cstr_paper.yaml"), "-q", "--no-timings", "--set", "cost.target=[0.05,0,0,0]",
        "-o", T("cstr_target"), cwd=source)
    run("solve", config("pendulum_rnn_swingup.yaml"), "-q", "--no-timings", "-o", T("net"), cwd=source)
    run("simulate", config("pendulum_rnn_swingup.yaml"), "-q", "--policy", T("net/result.json"),
        "-o", T("net_sim"), cwd=source)
    # sigma = 0.05 open loop with a divergence bound of 1: 5 of the 20 samples diverge (measured).
    run("simulate", config("cstr_paper.yaml"), "-q", "--policy", T("cstr_target/result.json"),
        "--set", "simulation.samples=20", "--set", "simulation.noise=0.05", "--set", "simulation.divergence_bound=1",
        "--set", "simulation.feedback=none", "-o", T("diverging"), cwd=source)

    # 1. A network policy's stats.csv has empty nominal columns; plot.py plots every folder it can
    #    (also those after one it cannot) and names the ones it cannot.
    with open(T("net_sim/stats.csv")) as f:
        row = next(csv.DictReader(f))
    check(row["nominal_x1"] == "", "a network policy's stats.csv has empty nominal columns")
    os.makedirs(T("not_output"))
    done = subprocess.run([python, os.path.join(source, "scripts", "plot.py"), T("net_sim"), T("not_output"),
                           T("cstr_target")], capture_output=True, text=True)
    check(done.returncode == 1, f"plot.py exits 1 when a folder cannot be plotted (exit {done.returncode})")
    check("not_output: cannot plot" in done.stderr and "could not plot: " + T("not_output") in done.stderr,
          "plot.py names the folder it cannot plot")
    check("Traceback" not in done.stderr, "no traceback: " + done.stderr[-300:])
    for png in ("net_sim/samples.png", "net_sim/stats.png", "net_sim/controls.png", "cstr_target/states.png",
                "cstr_target/controls.png", "cstr_target/cost.png"):
        check(os.path.exists(T(png)) and os.path.getsize(T(png)) > 1000, f"{png} written")

    plot.RECORD = []
    figures = lambda: {os.path.basename(p): f for p, f in plot.RECORD}  # noqa: E731

    def horizontal_levels(ax):
        return [line.get_ydata()[0] for line in ax.get_lines()
                if len(set(line.get_ydata())) == 1 and line.get_label() == "cost target"]

    # 14. The reference line is the configured cost.target, not 0.
    plot.plot_solve(T("cstr_target"), None)
    states = figures()["states.png"]
    check(horizontal_levels(states.axes[0]) == [0.05], f"x1's reference is cost.target[0] = 0.05: "
          f"{horizontal_levels(states.axes[0])}")
    check(horizontal_levels(states.axes[1]) == [0.0], "x2's reference is cost.target[1] = 0")
    # 19. Integer ticks on the iteration axis of cost.png.
    cost = figures()["cost.png"]
    for ax in cost.axes:
        ticks = [t for t in ax.get_xticks() if ax.get_xlim()[0] <= t <= ax.get_xlim()[1]]
        check(ticks and all(float(t).is_integer() for t in ticks), f"integer iteration ticks: {ticks}")

    # 17. A network shows its 2 visible states (32 with --hidden); the title clears the axes.
    plot.RECORD.clear()
    plot.plot_solve(T("net"), None)
    net_states = figures()["states.png"]
    check(len([a for a in net_states.axes if a.get_visible()]) == 2, "network: the 2 visible states only")
    check(horizontal_levels(net_states.axes[1]) == [0.9], "network: visible x2's reference is 0.9 (upright, "
          f"scale 0.9): {horizontal_levels(net_states.axes[1])}")
    plot.RECORD.clear()
    plot.plot_solve(T("net"), None, hidden=True)
    all_states = figures()["states.png"]
    check(len([a for a in all_states.axes if a.get_visible()]) == 32, "network with --hidden: all 32 states")
    for fig in (net_states, all_states, states):
        renderer = fig.canvas.get_renderer()
        title = fig._suptitle.get_window_extent(renderer)
        top = max(ax.get_tightbbox(renderer).y1 for ax in fig.axes if ax.get_visible())
        check(title.y0 >= top, f"the title ({title.y0:.0f} px) is above the axes ({top:.0f} px)")
        check(title.x0 >= 0 and title.x1 <= fig.bbox.width, "the title fits the figure's width")

    # 15, 16. stats.png: mean +- one std (not the standard error); the samples still running
    # when some diverge; controls.png of the applied controls.
    plot.RECORD.clear()
    plot.plot_simulate(T("diverging"), None, 10)
    with open(T("diverging/summary.json")) as f:
        summary = json.load(f)
    check(0 < summary["diverged"] < summary["samples"], f"some samples diverge ({summary['diverged']})")
    with open(T("diverging/stats.csv")) as f:
        stats = list(csv.DictReader(f))
    stats_fig = figures()["stats.png"]
    band = stats_fig.axes[0].collections[0].get_paths()[0].vertices
    i = 40  # t = 2 s, where the spread is large
    t = float(stats[i]["t"])
    at = [y for x, y in band if abs(x - t) < 1e-12]
    mean, std, se = (float(stats[i][k]) for k in ("mean_x1", "std_x1", "se_x1"))
    check(len(at) >= 2 and abs(max(at) - min(at) - 2 * std) < 1e-9 * max(1, std) and std > 2 * se,
          f"the band is mean +- std ({2 * std:.4g} wide at t = {t}), not +- s.e. ({2 * se:.4g})")
    running = [a for a in stats_fig.axes if a.get_visible()][-1]
    check(running.get_ylabel() == "samples running", "a panel of the samples still running")
    counts = list(running.get_lines()[0].get_ydata())
    check(counts[0] == summary["samples"] and counts[-1] == summary["samples"] - summary["diverged"],
          f"samples running: {counts[0]} at t = 0, {counts[-1]} at the end")
    check("the 15 of 20 samples that never diverged" in stats_fig._suptitle.get_text().replace("\n", " "),
          "the title says over how many samples")
    title = stats_fig._suptitle.get_window_extent(stats_fig.canvas.get_renderer())
    check(title.x0 >= 0 and title.x1 <= stats_fig.bbox.width, "the long stats.png title fits the figure's width")
    controls = figures()["controls.png"]
    check(len(controls.axes) == 2 and len(controls.axes[0].get_lines()) >= 10,
          "controls.png: u1, u2 of the sampled runs (and the policy's ubar)")

    # An ode model's own names: every state and control panel is labelled with them, in the
    # solve folder and in a simulate folder (its states counted from stats.csv).
    run("solve", config("heated_tanks_transport.yaml"), "-q", "--no-timings", "-o", T("tanks"), cwd=source)
    run("simulate", config("heated_tanks_transport.yaml"), "-q", "--no-timings", "--policy",
        T("tanks/result.json"), "--set", "simulation.samples=2", "-o", T("tanks_sim"), cwd=source)
    with open(T("tanks/result.json")) as f:
        model = json.load(f)["config"]["model"]
    for folder, state_png, control_png in (("tanks", "states.png", "controls.png"),
                                           ("tanks_sim", "samples.png", "controls.png")):
        plot.RECORD.clear()
        if folder == "tanks":
            plot.plot_solve(T(folder), None)
        else:
            plot.plot_simulate(T(folder), None, 2)
        labels = [a.get_ylabel() for a in figures()[state_png].axes if a.get_visible()]
        check(labels == model["states"], f"{folder}/{state_png}: the model's state names {labels}")
        labels = [a.get_ylabel().replace(" applied", "") for a in figures()[control_png].axes if a.get_visible()]
        check(labels == model["controls"], f"{folder}/{control_png}: the model's control names {labels}")

    # 18. plot.py --sweep DIR: final cost against the delay.
    os.makedirs(T("sweep"))
    with open(T("sweep/sweep.csv"), "w") as f:
        f.write("delay,k,final_cost,iterations,status,solve_time_s\n0.2,4,0.975,21,converged,\n"
                "0.1,2,2.057,31,converged,\n0.3,6,1.5,100,iteration_limit,\n")
    plot.RECORD.clear()
    plot.plot_sweep(T("sweep"), None)
    sweep_fig = figures()["sweep.png"]
    line = sweep_fig.axes[0].get_lines()[0]
    check(list(line.get_xdata()) == [0.1, 0.2, 0.3] and list(line.get_ydata()) == [2.057, 0.975, 1.5],
          "sweep.png: final cost against the sorted delays")
    done = subprocess.run([python, os.path.join(source, "scripts", "plot.py"), "--sweep", T("sweep")],
                          capture_output=True, text=True)
    check(done.returncode == 0 and os.path.getsize(T("sweep/sweep.png")) > 1000, "plot.py --sweep DIR writes sweep.png")

print(f"check_plot.py: {len(failures)} failure(s)")
sys.exit(1 if failures else 0)
