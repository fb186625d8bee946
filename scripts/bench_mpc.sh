#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Benchmark (not a test): the time of one MPC re-solve on the paper CSTR (shrinking
# horizon from 100, 2 iterations per re-solve, sigma = 0.05) and on the pendulum network
# (shrinking from 50, 3 iterations, sigma = 0.2, damping-0.05 plant, observer network, and again
# with observer kalman: its filter step is in the process CPU column), one thread, run
# ROUNDS times interleaved. Per round: the wall-clock re-solve time median / p95 / max from
# summary.json (first solves at i = 0 excluded), the same in the worker thread's CPU time
# (resolve_cpu_time_s: what the solve itself costs, not inflated by other load), and the
# process's user CPU time divided by the re-solves (everything the run does: an upper bound). The real-time targets: p95 < 2 ms (CSTR, dt = 50 ms), < 20 ms (network,
# dt = 20 ms). Prints the load next to the numbers.
# Usage: scripts/bench_mpc.sh [OUTPUT_DIR]  (default out/bench_mpc; DDPD=path; ROUNDS=3)
set -euo pipefail
cd "$(dirname "$0")/.."
python=${PYTHON:-/usr/bin/python3}
[[ -x $python ]] || python=python3
out=${1:-out/bench_mpc}
ddpd=${DDPD:-build/ddpd}
rounds=${ROUNDS:-3}
[[ -x $ddpd ]] || { echo "bench_mpc.sh: $ddpd not found; run scripts/setup.sh first" >&2; exit 2; }
mkdir -p "$out"
run() {  # name config mpc-section (ddpd replaces its own earlier result in $out/name)
  /usr/bin/time -f "%U" -o "$out/$1.cpu" "$ddpd" mpc "$2" -q -o "$out/$1" --set "mpc=$3"
  "$python" - "$out/$1" "$(cat "$out/$1.cpu")" "$1" <<'PY'
import csv, json, sys
d, cpu, name = sys.argv[1], float(sys.argv[2]), sys.argv[3]
s = json.load(open(f"{d}/summary.json"))
t = s["resolve_time_s"]
n = sum(1 for r in csv.DictReader(open(f"{d}/steps.csv")) if r["i"] != "0")
c = s["resolve_cpu_time_s"]
print(f"{name:<8} re-solves {n:>5}  wall median {1e3*t['median']:7.3f} p95 {1e3*t['p95']:7.3f} max {1e3*t['max']:7.3f} ms"
      f"  thread CPU median {1e3*c['median']:7.3f} p95 {1e3*c['p95']:7.3f} max {1e3*c['max']:7.3f} ms"
      f"  process user CPU / re-solve {1e3*cpu/n:7.3f} ms  dt/p95(wall) {s['real_time_factor']:.1f}")
PY
}
echo "uptime before: $(uptime | sed 's/.*load/load/')"
for round in $(seq "$rounds"); do
  run cstr configs/cstr_paper.yaml "{shrinking: true, max_iterations: 2, noise: 0.05, samples: 20, seed: 1, threads: 1}"
  run network configs/pendulum_rnn_swingup.yaml "{shrinking: true, max_iterations: 3, noise: 0.2, samples: 4,
    seed: 0, threads: 1, plant: {model: {type: pendulum, dt: 0.02, damping: 0.05}, initial_state: [0, 0]}}"
  run kalman configs/pendulum_rnn_swingup.yaml "{shrinking: true, max_iterations: 3, noise: 0.2, samples: 4,
    seed: 0, threads: 1, observer: kalman,
    plant: {model: {type: pendulum, dt: 0.02, damping: 0.05}, initial_state: [0, 0]}}"
done
echo "uptime after: $(uptime | sed 's/.*load/load/')"
