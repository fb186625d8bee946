#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Behaviour check for refactors: runs every shipped problem config through `solve` and then
# `simulate` (on that solve's own result.json), and `train` on the tiny training config, with
# two ddpd binaries and --no-timings, and compares the result files byte for byte:
# trajectory.csv gains.csv feedforward.csv iterations.csv samples.csv stats.csv, the weights file,
# result.json and summary.json. Prints one line per compared file (same / DIFFERENT / missing) and a summary; exits 1
# when any file differs or is missing, 0 when all are identical.
# Usage: scripts/compare_outputs.sh OLD_BINARY NEW_BINARY
#   OUT (default: a new temporary directory, removed at the end unless KEEP=1; if given it must
#   be new or empty)
set -uo pipefail
[[ $# -eq 2 ]] || { sed -n '2,10p' "$0" >&2; exit 2; }
old=$(realpath "$1") new=$(realpath "$2")
for bin in "$old" "$new"; do [[ -x $bin ]] || { echo "compare_outputs.sh: $bin is not executable" >&2; exit 2; }; done
cd "$(dirname "$0")/.."
# OUT must be new or empty: the script moves and removes run directories inside it.
if [[ -n ${OUT:-} && -e $OUT && -n $(ls -A "$OUT" 2>/dev/null) ]]; then
  echo "compare_outputs.sh: OUT=$OUT exists and is not empty; give a new or empty directory" >&2
  exit 2
fi
out=${OUT:-$(mktemp -d)}
mkdir -p "$out"
[[ -n ${OUT:-} || ${KEEP:-0} == 1 ]] || trap 'rm -rf "$out"' EXIT

same=0 different=0
compare() {  # compare LABEL FILE...: each FILE relative to $out/{old,new}
  local label=$1 file
  shift
  for file in "$@"; do
    local a=$out/old/$file b=$out/new/$file
    if [[ ! -e $a && ! -e $b ]]; then continue; fi
    if [[ ! -e $a || ! -e $b ]]; then
      echo "missing    $file ($label)"; different=$((different + 1))
    elif cmp -s "$a" "$b"; then
      echo "same       $file"; same=$((same + 1))
    else
      echo "DIFFERENT  $file ($label): $(cmp "$a" "$b" 2>&1 | head -1)"; different=$((different + 1))
    fi
  done
}
run() {  # run SIDE BINARY ARGS...: exit code into $out/SIDE/exit_codes
  local side=$1 bin=$2
  shift 2
  "$bin" "$@" -q --no-timings >>"$out/$side.log" 2>&1
  echo "$* -> $?" >>"$out/$side/exit_codes"
}

for side in old new; do mkdir -p "$out/$side"; : >"$out/$side/exit_codes"; done
csvs=(trajectory.csv gains.csv feedforward.csv iterations.csv result.json)
# Both binaries write to the same path ($out/run/...), moved aside afterwards, so that recorded
# paths (the weights file records its output path) are the same for both.
for config in configs/*.yaml; do
  name=$(basename "$config" .yaml)
  [[ $name == train_* ]] && continue
  for side in old new; do
    bin=$old; [[ $side == new ]] && bin=$new
    rm -rf "$out/run"; mkdir -p "$out/run"
    run "$side" "$bin" solve "$config" -o "$out/run/$name"
    [[ -f $out/run/$name/result.json ]] &&
      run "$side" "$bin" simulate "$config" --policy "$out/run/$name/result.json" -o "$out/run/${name}_simulate"
    mv "$out/run"/* "$out/$side/" 2>/dev/null
  done
  compare "solve $config" "${csvs[@]/#/$name/}"
  compare "simulate $config" "${name}_simulate/samples.csv" "${name}_simulate/stats.csv" "${name}_simulate/summary.json"
done
for side in old new; do
  bin=$old; [[ $side == new ]] && bin=$new
  rm -rf "$out/run"; mkdir -p "$out/run"
  run "$side" "$bin" train configs/train_pendulum_tiny.yaml -o "$out/run/train_tiny/weights.json"
  mv "$out/run"/* "$out/$side/" 2>/dev/null
done
compare "train configs/train_pendulum_tiny.yaml" train_tiny/weights.json
compare "exit codes" exit_codes

echo "compare_outputs.sh: $same identical, $different different or missing ($old vs $new)"
((different == 0))
