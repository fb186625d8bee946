#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Builds the libFuzzer targets of tests/fuzz (in the instrumented build of
# scripts/build_instrumented.sh: clang, ASan + UBSan) and runs each for a bounded time on a seed
# corpus made from configs/*.yaml, data/*.json and the outputs of two small solves, then prints
# one summary line per target (executions, seconds, no crash) from libFuzzer's final stats.
# Exit status 1 if any target found something; its input is kept in the artifacts directory.
#
# Environment:
#   DDPD_FUZZ_SECONDS   seconds per target (default 10: five targets on two cores run in three
#                       rounds, about 35 s; the clean-clone CI run at 5e3234f took 19 min 46 s
#                       with 30, and 18 min 25 s at 5fbe831 with 15, too close to the 20-minute
#                       budget)
#   DDPD_FUZZ_JOBS      targets run at the same time (default: nproc; each is single-threaded)
#   DDPD_FUZZ_TARGETS   space-separated subset of the targets (default: all of tests/fuzz)
#   DDPD_FUZZ_ARTIFACTS where crashing inputs and each target's log go
#                       (default: DDPD_ASAN_DIR/fuzz-artifacts)
#   DDPD_ASAN_DIR       the instrumented build directory (default build-asan)
# Arguments are passed to every libFuzzer run (e.g. -seed=1, -max_len=4096).
#
# Limits, why: -rss_limit_mb=2048 and -malloc_limit_mb=1024 make "absurd memory" a finding (a
# small input must not make a loader allocate a gigabyte) while leaving room for ASan's own
# overhead; -timeout=10 makes a single input that runs for 10 s (a hang) a finding. The
# harnesses skip work whose size is legitimately large by config (see their comments).
# The corpus is a temporary directory: nothing the fuzzers generate is kept except findings.
set -euo pipefail
cd "$(dirname "$0")/.."
dir=${DDPD_ASAN_DIR:-build-asan}
seconds=${DDPD_FUZZ_SECONDS:-10}
jobs=${DDPD_FUZZ_JOBS:-$(nproc)}
artifacts=${DDPD_FUZZ_ARTIFACTS:-$dir/fuzz-artifacts}
if [[ -n ${DDPD_FUZZ_TARGETS:-} ]]; then
  read -r -a targets <<<"$DDPD_FUZZ_TARGETS"
else
  targets=()
  for f in tests/fuzz/fuzz_*.cpp; do targets+=("$(basename "$f" .cpp)"); done
fi

DDPD_ASAN_DIR=$dir bash scripts/build_instrumented.sh ddpd "${targets[@]}"

work=$(mktemp -d "${TMPDIR:-/tmp}/ddpd-fuzz.XXXXXX")
trap 'rm -rf "$work"' EXIT
mkdir -p "$artifacts"

# Seeds. The solves give a real result.json (policy) and trajectory.csv (controls); the tiny
# training run gives a small weights file next to the shipped 120 kB one (mutating a small valid
# file reaches the checks behind the first syntax error much more often).
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=0}  # the seed runs only; leaks are not their concern
"$dir/ddpd" solve configs/linear_delayed.yaml -q -o "$work/solve_linear" </dev/null
"$dir/ddpd" solve configs/pendulum_swingup.yaml -q -o "$work/solve_pendulum" </dev/null
"$dir/ddpd" train configs/train_pendulum_tiny.yaml -q -o "$work/tiny_rnn.json" \
  --set network.units=3 --set network.delay_steps=1 --set training.epochs=1 </dev/null
unset ASAN_OPTIONS
seed() {  # seed TARGET FILE...: copies, named DIR_FILE so that two result.json do not clash
  local t=$1 f
  shift
  mkdir -p "$work/corpus/$t"
  for f in "$@"; do cp "$f" "$work/corpus/$t/$(basename "$(dirname "$f")")_$(basename "$f")"; done
}
seed fuzz_config configs/*.yaml  # problem and training configs: the target reads each as both
# Seeds with --set lines, so the override path starts covered.
printf '#set model.delay=0.2\n#set solver.line_search={type: fixed, alpha: 0.5}\n#set initial_controls.file=x.csv\n' \
  | cat - configs/cstr_paper.yaml >"$work/corpus/fuzz_config/with_overrides.yaml"
printf '#set network.units=4\n#set training.keep=last\n' | cat - configs/train_pendulum_tiny.yaml \
  >"$work/corpus/fuzz_config/train_with_overrides.yaml"
# Constraints: every form of path, terminal and rate, on an expression model and a built-in one.
cat - configs/linear_rate_penalty.yaml >"$work/corpus/fuzz_config/constraints_discrete.yaml" <<'YAML'
#set solver.constraints={tolerance: 1e-5, max_outer: 5}
YAML
cat >>"$work/corpus/fuzz_config/constraints_discrete.yaml" <<'YAML'
constraints:
  control: {lower: -2, upper: 2}
  path:
    - x1 >= -0.5
    - "u - lag(u, 2) <= 0.3"
    - {expr: "x2 + 0.1*lag(x1, 1)", type: "<=", soft: {weight: 10, penalty: l2}}
  terminal: [x1 == 0, {expr: x2, type: ">=", soft: {weight: 1}}]
  rate: {u: 0.5}
YAML
cat - configs/cstr_paper.yaml >"$work/corpus/fuzz_config/constraints_cstr.yaml" <<'YAML'
#set constraints.path=[x4 <= 0.02, "x1 + 0.5 >= 0", "delay(x2, 0.1) - u1 == 0"]
YAML
seed fuzz_weights data/*.json "$work/tiny_rnn.json"
seed fuzz_policy "$work/solve_linear/result.json" "$work/solve_pendulum/result.json"
seed fuzz_controls_csv "$work/solve_linear/trajectory.csv" "$work/solve_pendulum/trajectory.csv"
# Expression seeds: a mode byte (0 discrete, 1 euler, 2 rk4), the x and y equations, a cost.
mkdir -p "$work/corpus/fuzz_expression"
printf '\x01-x + delay(y, tau)*u\n0.5 - y - (x + 0.5)*exp(25*y/(y + 2))\n0.5*(x^2 + y^2) + 0.05*u^2' \
  >"$work/corpus/fuzz_expression/cstr_like"
printf '\x02sin(lag(x, 2)) + atan2(y, 1 + x^2)*u\npow(1.5 + cos(y), 1.2) - tanh(x)/sqrt(2 + t)\ncosh(x - y) + log(2 + u^2)' \
  >"$work/corpus/fuzz_expression/rk4_functions"
printf '\x00x + 0.1*y\ny + 0.1*(u - 0.5*lag(x, 3))\nx^2 + 1e-3*u^2 + .5*y^2 + 2.5E+4*0' >"$work/corpus/fuzz_expression/linear"

# Huge models: mode byte 3 * j + kind adds 100, 3000 or 20000 controls and parameters (j = 1..3).
printf '\x0ax + q2999*c2999\ny + 0.1*u\nx^2 + c0^2' >"$work/corpus/fuzz_expression/huge_controls"
# Deep JSON (within and beyond the 256-level bound) and a weights file whose recorded
# observation plant names itself.
python3 - "$work/corpus/fuzz_weights" data/pendulum_rnn.json <<'PY'
import json, sys
out, source = sys.argv[1], sys.argv[2]
text = open(source).read()
for depth in (250, 300):
    open(f"{out}/deep_{depth}.json", "w").write(
        text.replace('"kind": "pendulum",', '"kind": "pendulum", "deep": ' + "[" * depth + "]" * depth + ",", 1))
open(f"{out}/self_plant.json", "w").write(
    text.replace('"kind": "pendulum",', '"kind": "pendulum", "plant": {"type": "rnn", "weights": "fuzz.json"},', 1))
PY
# A huge model config: 5000 controls and parameters.
python3 - "$work/corpus/fuzz_config/huge_model.yaml" <<'PY'
import sys
n = 5000
open(sys.argv[1], "w").write(
    "model:\n  type: discrete\n  states: [x]\n  controls: [" + ", ".join(f"u{i}" for i in range(n)) +
    "]\n  parameters: {" + ", ".join(f"p{i}: 1" for i in range(n)) + "}\n  equations:\n    x: x + p1*u0\n"
    "initial_state: [0]\nhorizon: 2\ncost: {type: expression, stage: x^2 + u0^2}\n")
PY
dictionary() {
  case $1 in
    fuzz_config) echo tests/fuzz/yaml.dict ;;
    fuzz_weights | fuzz_policy) echo tests/fuzz/json.dict ;;
    fuzz_controls_csv) echo tests/fuzz/csv.dict ;;
    fuzz_expression) echo tests/fuzz/expression.dict ;;
  esac
}

run() {  # run TARGET: one bounded libFuzzer run; its log in $artifacts/TARGET.log
  local t=$1 dict
  shift
  mkdir -p "$work/corpus/$t"
  dict=$(dictionary "$t")
  local status=0
  # Run from the repository root: the config seeds name data/pendulum_rnn.json relative to it.
  # stdin is /dev/null so that a fuzzed path such as /dev/stdin cannot wait for a terminal.
  "$dir/tests/fuzz/$t" -max_total_time="$seconds" -print_final_stats=1 -rss_limit_mb=2048 -malloc_limit_mb=1024 \
    -timeout=10 -artifact_prefix="$artifacts/$t-" ${dict:+-dict="$dict"} "$@" "$work/corpus/$t" \
    </dev/null >"$artifacts/$t.log" 2>&1 || status=$?
  echo "$status" >"$work/$t.status"
}

start=$(date +%s)
running=0
for t in "${targets[@]}"; do
  if ((running >= jobs)); then wait -n || true; running=$((running - 1)); fi
  run "$t" "$@" &
  running=$((running + 1))
done
wait || true

failed=0
for t in "${targets[@]}"; do
  status=$(cat "$work/$t.status" 2>/dev/null || echo 1)
  log=$artifacts/$t.log
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  rss=$(sed -n 's/^stat::peak_rss_mb: *//p' "$log" | tail -1)
  secs=$(sed -n 's/^Done [0-9]* runs in \([0-9]*\) second.*/\1/p' "$log" | tail -1)
  corpus=$(find "$work/corpus/$t" -type f | wc -l)
  if [[ $status == 0 && -n $execs ]]; then
    echo "fuzz.sh: $t: ${execs} executions in ${secs:-$seconds} s, no crash (corpus $corpus inputs, peak RSS ${rss:-?} MB)"
  else
    failed=1
    echo "fuzz.sh: $t: FOUND A PROBLEM (exit $status) after ${execs:-?} executions; log $log:"
    grep -E 'ERROR|FUZZ FINDING|SUMMARY|Test unit written|==[0-9]+==' "$log" | head -20 || true
  fi
done
echo "fuzz.sh: ${#targets[@]} targets, ${seconds} s each, $jobs at a time, $(( $(date +%s) - start )) s"
exit "$failed"
