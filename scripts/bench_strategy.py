#!/usr/bin/env python3
"""The solver-strategy table: every case of the robustness set, solved by one or more ddpd
binaries, with iterations, backward passes (all attempts, failed ones included), final J,
status and the median solve time of REPEAT solves (CPU time of the solve as ddpd bench reports
it is not available per pass, so this is wall time: read it next to the load printed first).

Usage: scripts/bench_strategy.py [--repeat R] [--cases NAME,...] LABEL=BINARY [LABEL=BINARY ...]
Prints a Markdown table (one row per case and binary) and the totals of passes per binary.
"""
import argparse, csv, json, os, subprocess, sys, tempfile

CSTR = "configs/cstr_paper.yaml"
CASES = []
for tau in (0.0, 0.25, 0.5, 1.0):
    for n in (100, 400):
        CASES.append((f"cstr tau={tau:g} N={n}", CSTR, [f"model.delay={tau}", f"horizon={n}"]))
CASES += [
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
]


def run(binary, config, sets, repeat):
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "r")
        args = [binary, "solve", config, "-q", "-o", out]
        for s in sets:
            args += ["--set", s]
        proc = subprocess.run(args, capture_output=True, text=True)
        if proc.returncode not in (0, 3):
            return {"status": f"exit {proc.returncode}", "J": float("nan"), "it": 0, "passes": 0, "t": float("nan")}
        status = proc.returncode
        res = json.load(open(os.path.join(out, "result.json")))
        with open(os.path.join(out, "iterations.csv")) as f:
            passes = sum(int(r["backward_passes"]) for r in csv.DictReader(f))
        s = res["summary"]
    times = []
    for _ in range(repeat):
        with tempfile.TemporaryDirectory() as tmp:
            name = os.path.join(tmp, "bench.csv")
            args = [binary, "bench", config, "--repeat", "1", "--csv", name]
            for x in sets:
                args += ["--set", x]
            subprocess.run(args, capture_output=True, check=True)
            rows = list(csv.reader(open(name)))
            head = rows[0]
            med = [r for r in rows if r[0] == "median"][0]
            times.append(float(med[head.index("solve_s")]))
    times.sort()
    t = times[len(times) // 2] if times else float("nan")
    return {"status": s["status"], "J": s["final_cost"], "it": s["iterations"], "passes": passes,
            "t": t, "active": s.get("active_bounds"), "kkt": s.get("kkt_residual")}



def fmt(value, spec="d"):
    return "—" if value is None else format(value, spec)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--cases", default="")
    p.add_argument("--set", action="append", default=[], help="extra --set for every case")
    p.add_argument("binaries", nargs="+")
    a = p.parse_args()
    bins = [b.split("=", 1) for b in a.binaries]
    cases = [c for c in CASES if not a.cases or any(k in c[0] for k in a.cases.split(","))]
    print("load:", open("/proc/loadavg").read().split()[:3])
    print("| case | binary | status | iterations | passes | J | active_bounds | kkt_residual | solve ms |")
    print("|---|---|---|---:|---:|---:|---:|---:|---:|")
    total = {l: 0 for l, _ in bins}
    for name, config, sets in cases:
        for label, binary in bins:
            r = run(binary, config, sets + a.set, a.repeat)
            total[label] += r["passes"]
            print(f"| {name} | {label} | {r['status']} | {r['it']} | {r['passes']} | {r['J']:.12g} | {fmt(r.get('active'))} | {fmt(r.get('kkt'), '.1e')} | {1e3 * r['t']:.2f} |", flush=True)
    print("total backward passes:", ", ".join(f"{l} {v}" for l, v in total.items()))


if __name__ == "__main__":
    main()
