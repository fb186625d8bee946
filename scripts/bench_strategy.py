#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""The solver-strategy table: every case of the robustness set, solved by one or more ddpd
binaries, with iterations, backward passes (all attempts, failed ones included), final J, its
change against the first binary, status and the solve time (the median of `ddpd bench --repeat
R` in one process, wall time: read it next to the load printed first). The binaries take turns
on each case.

Usage: scripts/bench_strategy.py [--repeat R] [--cases NAME,...] [--set KEY=VALUE]
                                 LABEL=BINARY[@KEY=VALUE[,KEY=VALUE...]] ...
`@...` adds settings for that binary only, e.g. `off=build/ddpd@solver.line_search.max_alpha=1`.
`--repeat 0` skips the timing. `--wide` solves a wider grid instead (the paper CSTR at
τ ∈ {0, 0.1, 0.25, 0.5, 0.75, 1, 1.5} × N ∈ {50, 100, 200, 400} × both cost windows, the pendulum
and RNN swing-ups at N ∈ {60, 100, 150}; at τ = 0 both windows are the same cost, so once: 58
cases), to see how a strategy does off the set it was chosen on. Prints a Markdown table (one row per case and binary; `*` marks
the twelve-case pass-count set) and the totals of backward passes per binary over that
set and over all cases.
"""
import argparse, csv, json, os, subprocess, tempfile

CSTR = "configs/cstr_paper.yaml"
CASES = []  # (name, config, settings, in the twelve-case pass-count set)
for tau in (0.0, 0.25, 0.5, 1.0):
    for n in (100, 400):
        CASES.append((f"cstr tau={tau:g} N={n}", CSTR, [f"model.delay={tau}", f"horizon={n}"], True))
GOAL = {"cstr current-cost", "cstr luus fine", "pendulum swing-up", "rnn swing-up"}
CASES += [(name, config, sets, name in GOAL) for name, config, sets in [
    ("cstr current-cost", CSTR, ["cost.window=current"]),
    ("cstr ilqr", CSTR, ["solver.method=ilqr"]),
    ("cstr box +-0.5", CSTR, ["constraints.control.lower=-0.5", "constraints.control.upper=0.5"]),
    ("cstr box asym", CSTR, ["constraints.control.lower=[-0.2,-1.0]", "constraints.control.upper=[1.0,0.25]"]),
    ("cstr box +-0.5 ilqr", CSTR, ["constraints.control.lower=-0.5", "constraints.control.upper=0.5", "solver.method=ilqr"]),
    ("cstr box asym ilqr", CSTR, ["constraints.control.lower=[-0.2,-1.0]", "constraints.control.upper=[1.0,0.25]", "solver.method=ilqr"]),
    ("cstr luus fine", "configs/cstr_luus_fine.yaml", []),
    ("pendulum swing-up", "configs/pendulum_swingup.yaml", []),
    ("pendulum limited", "configs/pendulum_swingup_limited.yaml", []),
    ("rnn swing-up", "configs/pendulum_rnn_swingup.yaml", []),
    ("rnn limited", "configs/pendulum_rnn_swingup_limited.yaml", []),
    ("cart-pole swing-up", "configs/cartpole_swingup.yaml", []),
]]

WIDE = []
for tau in (0, 0.1, 0.25, 0.5, 0.75, 1.0, 1.5):
    for n in (50, 100, 200, 400):
        for window in ("window", "current") if tau > 0 else ("window",):  # k = 0: the same cost
            sets = [f"model.delay={tau}", f"horizon={n}"] + (["cost.window=current"] if window == "current" else [])
            WIDE.append((f"cstr tau={tau:g} N={n} {window}", CSTR, sets, False))
for n in (60, 100, 150):
    WIDE.append((f"pendulum N={n}", "configs/pendulum_swingup.yaml", [f"horizon={n}"], False))
    WIDE.append((f"rnn N={n}", "configs/pendulum_rnn_swingup.yaml", [f"horizon={n}"], False))


def run(binary, config, sets, repeat):
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "r")
        args = [binary, "solve", config, "-q", "-o", out]
        for s in sets:
            args += ["--set", s]
        proc = subprocess.run(args, capture_output=True, text=True)
        if proc.returncode not in (0, 5):  # 5: written, not converged (the status column says why)
            return {"status": f"exit {proc.returncode}", "J": float("nan"), "it": 0, "passes": 0, "t": float("nan")}
        res = json.load(open(os.path.join(out, "result.json")))
        with open(os.path.join(out, "iterations.csv")) as f:
            passes = sum(int(r["backward_passes"]) for r in csv.DictReader(f))
        s = res["summary"]
    t = float("nan")
    if repeat > 0:
        with tempfile.TemporaryDirectory() as tmp:
            name = os.path.join(tmp, "bench.csv")
            args = [binary, "bench", config, "--repeat", str(repeat), "--csv", name]
            for x in sets:
                args += ["--set", x]
            subprocess.run(args, capture_output=True, check=True)
            rows = list(csv.reader(open(name)))
            med = [r for r in rows if r[0] == "median"][0]
            t = float(med[rows[0].index("solve_s")])
    return {"status": s["status"], "J": s["final_cost"], "it": s["iterations"], "passes": passes,
            "t": t, "active": s.get("active_bounds"), "kkt": s.get("kkt_residual")}


def fmt(value, spec="d"):
    return "—" if value is None else format(value, spec)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--repeat", type=int, default=10)
    p.add_argument("--cases", default="")
    p.add_argument("--wide", action="store_true", help="the 58-case grid instead of the set")
    p.add_argument("--set", action="append", default=[], help="extra --set for every case")
    p.add_argument("binaries", nargs="+")
    a = p.parse_args()
    bins = []
    for b in a.binaries:
        label, rest = b.split("=", 1)
        binary, _, extra = rest.partition("@")
        bins.append((label, binary, [x for x in extra.split(",") if x]))
    cases = [c for c in (WIDE if a.wide else CASES) if not a.cases or any(k in c[0] for k in a.cases.split(","))]
    print("load:", open("/proc/loadavg").read().split()[:3])
    print("| case | binary | status | iterations | passes | J | J vs first | active_bounds | kkt_residual | solve ms |")
    print("|---|---|---|---:|---:|---:|---:|---:|---:|---:|")
    goal = {label: 0 for label, _, _ in bins}
    failed = {label: 0 for label, _, _ in bins}
    worse = {label: 0 for label, _, _ in bins}  # J above the first binary's by > 1e-12 relative
    lower = {label: 0 for label, _, _ in bins}
    total = {label: 0 for label, _, _ in bins}
    for name, config, sets, in_goal in cases:
        first = None
        for label, binary, extra in bins:
            r = run(binary, config, sets + a.set + extra, a.repeat)
            failed[label] += r["status"].startswith("exit")  # counted apart: its 0 passes are no gain
            total[label] += r["passes"]
            if in_goal:
                goal[label] += r["passes"]
            if first is None:
                first = r["J"]
            change = (r["J"] - first) / abs(first) if first else float("nan")
            worse[label] += change > 1e-12
            lower[label] += change < -1e-12
            star = "*" if in_goal else ""
            print(f"| {name}{star} | {label} | {r['status']} | {r['it']} | {r['passes']} | {r['J']:.15g} | "
                  f"{change:+.1e} | {fmt(r.get('active'))} | {fmt(r.get('kkt'), '.1e')} | {1e3 * r['t']:.2f} |",
                  flush=True)
    print("(* the twelve-case pass-count set)")
    print("backward passes, goal-2 set:", ", ".join(f"{label} {v}" for label, v in goal.items()))
    print("backward passes, all cases:", ", ".join(f"{label} {v}" for label, v in total.items()))
    if any(failed.values()):
        print("RUNS THAT FAILED (exit code, counted as 0 passes above):",
              ", ".join(f"{label} {v}" for label, v in failed.items() if v))
    print("J against the first binary (relative, beyond 1e-12), worse / lower:",
          ", ".join(f"{label} {worse[label]} / {lower[label]}" for label, _, _ in bins[1:]))


if __name__ == "__main__":
    main()
