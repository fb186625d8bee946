#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# The cost of constraints on the paper CSTR, in one run: unconstrained (configs/cstr_paper.yaml),
# a control box |u| <= BOX (default 0.5), the state limit x4 <= 0.02
# (configs/cstr_state_limit.yaml), it with the box, and it with x2 <= 0.005. Each case is timed by `ddpd bench --repeat REPEAT`
# (default 10) in ROUNDS rounds (default 5) that alternate the cases, so that load changes hit
# all alike; the time is the median over every timed solve of a case. Iterations, backward passes
# and J come from the bench, outer iterations and the violation from `ddpd solve`'s result.json
# (all deterministic). Prints a Markdown table with the time ratios to the unconstrained and to
# the box-only solve.
#   scripts/bench_constraints.sh [DDPD]        (default build/ddpd; ROUNDS=, REPEAT=, BOX=)
set -euo pipefail
cd "$(dirname "$0")/.."
ddpd=${1:-build/ddpd}
rounds=${ROUNDS:-5}
repeat=${REPEAT:-10}
box=${BOX:-0.5}
python=${PYTHON:-python3}
[[ -x $ddpd ]] || { echo "bench_constraints.sh: $ddpd is not executable" >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
median() { sort -g | awk '{v[NR] = $1} END {print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2}'; }

box_set=(--set "constraints.control.lower=-$box" --set "constraints.control.upper=$box")
two_set=(--set "constraints.path=[x4 <= 0.02, x2 <= 0.005]")
names=("unconstrained" "box \\|u\\| ≤ $box" "x4 ≤ 0.02" "x4 ≤ 0.02, box \\|u\\| ≤ $box"
  "x4 ≤ 0.02, x2 ≤ 0.005")
cases=(0 1 2 3 4)
set_case() {  # case_args: the config and overrides of case $1
  case $1 in
    0) case_args=(configs/cstr_paper.yaml) ;;
    1) case_args=(configs/cstr_paper.yaml "${box_set[@]}") ;;
    2) case_args=(configs/cstr_state_limit.yaml) ;;
    3) case_args=(configs/cstr_state_limit.yaml "${box_set[@]}") ;;
    4) case_args=(configs/cstr_state_limit.yaml "${two_set[@]}") ;;
  esac
}

for c in "${cases[@]}"; do
  set_case "$c"
  "$ddpd" solve "${case_args[@]}" -q -o "$work/solve$c" >/dev/null 2>&1 || true  # not converged: exit 5
  [[ -f $work/solve$c/result.json ]] || { echo "bench_constraints.sh: case ${names[$c]} wrote no result" >&2; exit 1; }
done
for ((round = 1; round <= rounds; ++round)); do
  for c in "${cases[@]}"; do
    set_case "$c"
    "$ddpd" bench "${case_args[@]}" --repeat "$repeat" --csv "$work/bench.csv" >/dev/null
    awk -F, -v c="$c" '$1 != "run" && $1 != "median" {print c "," $8 "," $9 "," $11}' "$work/bench.csv" >> "$work/all.csv"
  done
done

solve_ms() { awk -F, -v c="$1" '$1 == c {print 1e3 * $4}' "$work/all.csv" | median; }
field() { awk -F, -v c="$1" -v f="$2" '$1 == c {print $f}' "$work/all.csv" | sort -u | paste -sd/; }
summary() {  # key of result.json's summary for case $1, or — when absent
  "$python" -c 'import json, sys
s = json.load(open(sys.argv[1]))["summary"]
v = s.get(sys.argv[2])
fmt = sys.argv[3] if len(sys.argv) > 3 else "%.15g"
print("—" if v is None else ((fmt % v) if isinstance(v, float) else v))' "$work/solve$1/result.json" "$2" "${3:-%.15g}"
}
t0=$(solve_ms 0) t1=$(solve_ms 1)
echo "| problem | solve (median, ms) | / unconstrained | / box only | iterations | outer iterations | backward passes | J | violation | status |"
echo "|---|---|---|---|---|---|---|---|---|---|"
for c in "${cases[@]}"; do
  t=$(solve_ms "$c")
  printf '| %s | %.2f | %.2f | %.2f | %s | %s | %s | %s | %s | %s |\n' "${names[$c]}" "$t" \
    "$(awk -v a="$t" -v b="$t0" 'BEGIN {print a / b}')" "$(awk -v a="$t" -v b="$t1" 'BEGIN {print a / b}')" \
    "$(field "$c" 2)" "$(summary "$c" outer_iterations)" "$(field "$c" 3)" "$(summary "$c" final_cost)" \
    "$(summary "$c" constraint_violation %.1e)" "$(summary "$c" status)"
done
echo
echo "$((rounds * repeat)) solves per case ($rounds rounds of $repeat); $(nproc) cores; load average at the end: $(uptime | sed 's/.*load average: //')"
