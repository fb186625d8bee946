#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Native dead time against the hand-augmented form of the same problem: configs/fopdt_deadtime.yaml
# with dead times of 10 and 40 steps (theta = 0.5 and 2.0 min at dt = 0.05 min), solved as
# written (the window carries the past controls) and with one shift state per step of dead time
# (scripts/augment_dead_time.py). Prints a Markdown table of median solve times
# (`ddpd bench --repeat ROUNDS`, default 21) and the J of each.
#   scripts/bench_dead_time.sh [DDPD]        (default build/ddpd; ROUNDS=, PYTHON=)
set -euo pipefail
cd "$(dirname "$0")/.."
ddpd=${1:-build/ddpd}
rounds=${ROUNDS:-21}
python=${PYTHON:-python3}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
config=configs/fopdt_deadtime.yaml

# "solve <ms>" and "final cost <J>" from ddpd bench's report.
measure() {
  "$ddpd" bench "$@" --repeat "$rounds" >"$work/report" 2>&1 || { cat "$work/report" >&2; exit 1; }
  solve=$(awk '$1 == "solve" {print $2}' "$work/report")
  cost=$(sed -n 's/.*final cost \([^ ]*\).*/\1/p' "$work/report")
}

echo "| dead time (steps) | native n, k | native solve (ms) | shift states n, k | shift-state solve (ms) | ratio | J native | J shift states |"
echo "|---|---|---|---|---|---|---|---|"
for steps in 10 40; do
  theta=$(awk -v s="$steps" 'BEGIN {printf "%.10g", s * 0.05}')
  measure "$config" --set "model.parameters.theta=$theta"
  native_ms=$solve native_cost=$cost
  native_shape=$(sed -n 's/.*n = \([0-9]*\), m = [0-9]*, k = \([0-9]*\),.*/\1, \2/p' "$work/report")
  "$python" scripts/augment_dead_time.py "$config" "$work/shift.yaml" --set "model.parameters.theta=$theta"
  measure "$work/shift.yaml"
  shift_shape=$(sed -n 's/.*n = \([0-9]*\), m = [0-9]*, k = \([0-9]*\),.*/\1, \2/p' "$work/report")
  ratio=$(awk -v a="$solve" -v b="$native_ms" 'BEGIN {printf "%.1f", a / b}')
  echo "| $steps | $native_shape | $native_ms | $shift_shape | $solve | $ratio | $native_cost | $cost |"
done
