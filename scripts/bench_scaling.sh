#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Per-iteration cost of the structured and the dense backend as the delay k and the horizon N
# grow, measured in one run on this machine (CSTR: n = 4, m = 2, two active blocks).
#   k in {0, 5, 10, 20, 40, 80, 160} at N = 100 (dense only while a point takes < DENSE_LIMIT s)
#   N in {100, 1000, 10000} at k = 10
#   the paper's RNN pendulum (configs/pendulum_rnn_swingup.yaml: n = 32, m = 1, k = 3), both
# Every point runs `ddpd bench` with a fixed number of iterations (ITERATIONS, default 5) and
# REPEAT solves (default 3) and reports the median time per backward pass and per iteration.
# Writes OUT/scaling.csv and OUT/scaling.png, prints the fitted exponents in k (from k = 20 up)
# and N, and the dense/structured ratios.
# Usage: scripts/bench_scaling.sh [OUT_DIR]   (default out/bench_scaling; DDPD=path/to/ddpd)
set -euo pipefail
cd "$(dirname "$0")/.."
python=${PYTHON:-/usr/bin/python3}
[[ -x $python ]] || python=python3
out=${1:-out/bench_scaling}
ddpd=${DDPD:-build/ddpd}
iterations=${ITERATIONS:-5}
repeat=${REPEAT:-3}
dense_limit=${DENSE_LIMIT:-60}
[[ -x $ddpd ]] || { echo "bench_scaling.sh: $ddpd not found; run scripts/setup.sh first" >&2; exit 2; }
mkdir -p "$out"
rows=$out/points.csv
: > "$rows"

bench() {  # config backend [--set ...]: appends the median row of one point
  local config=$1 backend=$2 csv=$out/point.csv
  shift 2
  "$ddpd" bench "$config" --repeat "$repeat" --csv "$csv" "$@" --set "solver.backend=$backend" \
    --set "solver.max_iterations=$iterations" --set solver.cost_tolerance=0 --set solver.step_tolerance=0 >/dev/null
  if [[ ! -s $rows ]]; then head -1 "$csv" > "$rows"; fi
  grep '^median,' "$csv" >> "$rows"
}

point() {  # backend k N, on the CSTR
  local delay
  delay=$("$python" -c "print(repr($2 * 0.05))")
  bench configs/cstr_paper.yaml "$1" --set "model.delay=$delay" --set "horizon=$3"
}

for backend in structured dense; do
  for k in 0 5 10 20 40 80 160; do
    start=$(date +%s.%N)
    point "$backend" "$k" 100
    took=$("$python" -c "print($(date +%s.%N) - $start)")
    echo "bench_scaling.sh: $backend k = $k N = 100: ${took%.*} s"
    if [[ $backend == dense ]] && "$python" -c "import sys; sys.exit(0 if $took > $dense_limit / 4 else 1)"; then
      echo "bench_scaling.sh: dense stops at k = $k (the next point would exceed ${dense_limit} s)"
      break
    fi
  done
  for N in 1000 10000; do
    [[ $backend == dense ]] && [[ $N == 10000 ]] && continue
    point "$backend" 10 "$N"
    echo "bench_scaling.sh: $backend k = 10 N = $N"
  done
  bench configs/pendulum_rnn_swingup.yaml "$backend"
  echo "bench_scaling.sh: $backend RNN pendulum"
done
rm -f "$out/point.csv"
"$python" scripts/scaling_report.py "$rows" "$out"
