#!/usr/bin/python3
# SPDX-License-Identifier: BSD-3-Clause
"""Table, fitted exponents and a log-log plot from bench_scaling.sh's points.csv."""

import csv
import math
import os
import sys


def fit(points):
    """Least-squares slope of log(time) against log(size)."""
    xs = [math.log(p[0]) for p in points]
    ys = [math.log(p[1]) for p in points]
    mx, my = sum(xs) / len(xs), sum(ys) / len(ys)
    return sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sum((x - mx) ** 2 for x in xs)


def main(rows_path, out):
    with open(rows_path) as f:
        rows = list(csv.DictReader(f))
    for r in rows:
        r["n"], r["m"], r["k"], r["N"] = int(r["n"]), int(r["m"]), int(r["k"]), int(r["N"])
        r["t"] = float(r["per_iteration_s"])
        r["tb"] = float(r["per_backward_pass_s"])
        r["model"] = "cstr" if (r["n"], r["m"]) == (4, 2) else "rnn"
    with open(os.path.join(out, "scaling.csv"), "w") as f:
        f.write("model,backend,n,m,k,N,per_iteration_s,per_backward_pass_s,iterations,backward_passes\n")
        for r in rows:
            f.write(f"{r['model']},{r['backend']},{r['n']},{r['m']},{r['k']},{r['N']},{r['t']!r},{r['tb']!r},"
                    f"{r['iterations']},{r['backward_passes']}\n")
    print(f"{'model':>6} {'backend':>10} {'n':>3} {'k':>5} {'N':>6} {'ms/iteration':>13} {'ms/backward':>12}")
    for r in rows:
        print(f"{r['model']:>6} {r['backend']:>10} {r['n']:>3} {r['k']:>5} {r['N']:>6} {1e3 * r['t']:>13.4f} "
              f"{1e3 * r['tb']:>12.4f}")
    rnn = {r["backend"]: r for r in rows if r["model"] == "rnn"}
    rows = [r for r in rows if r["model"] == "cstr"]
    by = {(r["backend"], r["k"], r["N"]): r for r in rows}
    for backend in ("structured", "dense"):
        in_k = [(r["k"], r["tb"]) for r in rows if r["backend"] == backend and r["N"] == 100 and r["k"] >= 20]
        in_n = [(r["N"], r["tb"]) for r in rows if r["backend"] == backend and r["k"] == 10]
        if len(in_k) >= 2:
            print(f"{backend}: backward pass time ~ k^{fit(in_k):.2f} (k >= 20, N = 100)")
        if len(in_n) >= 2:
            print(f"{backend}: backward pass time ~ N^{fit(in_n):.2f} (k = 10)")
    for k in (0, 5, 10, 20, 40, 80, 160):
        s, d = by.get(("structured", k, 100)), by.get(("dense", k, 100))
        if s and d:
            print(f"k = {k:>3}: dense / structured per backward pass = {d['tb'] / s['tb']:.1f}x")
    if "structured" in rnn and "dense" in rnn:
        s, d = rnn["structured"], rnn["dense"]
        print(f"RNN pendulum (n = {s['n']}, k = {s['k']}, N = {s['N']}): dense / structured per backward pass = "
              f"{d['tb'] / s['tb']:.1f}x, per iteration = {d['t'] / s['t']:.1f}x")
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("scaling_report.py: no matplotlib, no plot", file=sys.stderr)
        return 0
    fig, (ax_k, ax_n) = plt.subplots(1, 2, figsize=(11, 4))
    for backend, style in (("structured", "o-"), ("dense", "s--")):
        pk = sorted((r["k"], r["tb"]) for r in rows if r["backend"] == backend and r["N"] == 100 and r["k"] > 0)
        pn = sorted((r["N"], r["tb"]) for r in rows if r["backend"] == backend and r["k"] == 10)
        if pk:
            ax_k.loglog([p[0] for p in pk], [1e3 * p[1] for p in pk], style, label=backend)
        if pn:
            ax_n.loglog([p[0] for p in pn], [1e3 * p[1] for p in pn], style, label=backend)
    ax_k.set_xlabel("delay steps k (N = 100)")
    ax_n.set_xlabel("horizon N (k = 10)")
    for ax in (ax_k, ax_n):
        ax.set_ylabel("ms per backward pass")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
    fig.suptitle("CSTR (n = 4, m = 2): structured vs dense augmented-state backward pass")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "scaling.png"), dpi=120)
    print(f"scaling_report.py: wrote {os.path.join(out, 'scaling.png')}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]))
