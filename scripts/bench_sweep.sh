#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# In-process sweep against the shell loop it replaces: the paper CSTR over 21 delays
# (0:0.05:1, so k = 0..20), --no-timings, in ROUNDS interleaved rounds of
#   loop      for d in ...; do ddpd solve CONFIG -q --set model.delay=$d -o OUT/loop/delay_$d; done
#   parallel  scripts/sweep_delay.sh CONFIG "..." -j JOBS (xargs -P / GNU parallel, one process per delay)
#   sweep     ddpd sweep CONFIG --param model.delay --values 0:0.05:1 -j JOBS
#   sweep1    the same with -j 1
# Prints the median wall and CPU (user + sys) time of each over the rounds, and the ratios
# loop/sweep; checks once that the sweep's result files equal the loop's byte for byte.
# Usage: scripts/bench_sweep.sh [DDPD]   (default build/ddpd; ROUNDS default 5, JOBS default 2,
#   CONFIG default configs/cstr_paper.yaml, OUT default a new temporary directory)
set -euo pipefail
cd "$(dirname "$0")/.."
ddpd=$(realpath "${1:-build/ddpd}")
[[ -x $ddpd ]] || { echo "bench_sweep.sh: $ddpd is not executable" >&2; exit 2; }
rounds=${ROUNDS:-5} jobs=${JOBS:-2} config=${CONFIG:-configs/cstr_paper.yaml}
# OUT must be new or empty: each round removes the run directories of the one before.
if [[ -n ${OUT:-} && -e $OUT && -n $(ls -A "$OUT" 2>/dev/null) ]]; then
  echo "bench_sweep.sh: OUT=$OUT exists and is not empty; give a new or empty directory" >&2
  exit 2
fi
out=${OUT:-$(mktemp -d)}
[[ -n ${OUT:-} ]] || trap 'rm -rf "$out"' EXIT
mkdir -p "$out"
delays=$(awk 'BEGIN {for (i = 0; i <= 20; ++i) printf "%s ", i * 0.05}')
times=$out/times.csv
echo "round,what,wall_s,cpu_s" > "$times"

measure() {  # measure ROUND WHAT COMMAND...: wall and user+sys of the command and its children
  local round=$1 what=$2 rc=0
  shift 2
  local TIMEFORMAT='%3R %3U %3S'  # bash's time: milliseconds (GNU time prints 10 ms)
  # Exit 5 (every value written, one did not converge, e.g. with CONFIG's iteration limit) is a
  # complete run to time; any other failure ends the benchmark.
  { time "$@" >/dev/null 2>"$out/stderr.txt" || rc=$?; } 2>"$out/time.txt"
  ((rc == 0 || rc == 5)) || { cat "$out/stderr.txt" >&2; exit 1; }
  awk -v r="$round" -v w="$what" '{print r "," w "," $1 "," $2 + $3}' "$out/time.txt" >> "$times"
}
loop() {  # exit 5 (written, not converged) like the sweep's
  local d rc worst=0
  for d in $delays; do
    rc=0
    "$ddpd" solve "$config" -q --no-timings --set "model.delay=$d" -o "$out/loop/delay_$d" || rc=$?
    ((rc == 0 || rc == 5)) || return "$rc"
    ((rc == 0)) || worst=5
  done
  return "$worst"
}
export -f loop
export ddpd config out delays

for ((round = 1; round <= rounds; ++round)); do
  rm -rf "$out/loop" "$out/parallel" "$out/sweep" "$out/sweep1"
  measure "$round" loop bash -c loop
  measure "$round" parallel env DDPD="$ddpd" scripts/sweep_delay.sh "$config" "$delays" -j "$jobs" -o "$out/parallel" -- --no-timings
  measure "$round" sweep "$ddpd" sweep "$config" --param model.delay --values 0:0.05:1 -j "$jobs" --no-timings -q -o "$out/sweep"
  measure "$round" sweep1 "$ddpd" sweep "$config" --param model.delay --values 0:0.05:1 -j 1 --no-timings -q -o "$out/sweep1"
done

# The loop wrote OUT/loop/delay_D, the sweep OUT/sweep/delay_D: the same files but for the
# recorded output.directory; compare with that one line normalised.
differ=0
for d in $delays; do
  for f in result.json trajectory.csv iterations.csv feedforward.csv gains.csv; do
    cmp -s <(sed "s|$out/loop/|DIR/|" "$out/loop/delay_$d/$f") <(sed "s|$out/sweep/|DIR/|" "$out/sweep/delay_$d/$f") ||
      { echo "bench_sweep.sh: delay_$d/$f differs between the loop and the sweep" >&2; differ=1; }
  done
done

median() { sort -g | awk '{v[NR] = $1} END {print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2}'; }
pick() { awk -F, -v w="$1" -v f="$2" '$2 == w {print $f}' "$times" | median; }
printf '%-9s %10s %10s\n' what wall_s cpu_s
for what in loop parallel sweep sweep1; do printf '%-9s %10.3f %10.3f\n' "$what" "$(pick $what 3)" "$(pick $what 4)"; done
awk -v lw="$(pick loop 3)" -v lc="$(pick loop 4)" -v sw="$(pick sweep 3)" -v sc="$(pick sweep 4)" \
  -v pw="$(pick parallel 3)" -v s1="$(pick sweep1 3)" -v j="$jobs" \
  'BEGIN {printf "loop/sweep(-j %s): wall %.2fx, CPU %.2fx; sweep_delay.sh -j %s / sweep: wall %.2fx; loop / sweep -j 1: wall %.2fx\n", j, lw / sw, lc / sc, j, pw / sw, lw / s1}'
echo "bench_sweep.sh: $rounds interleaved rounds, 21 delays of $config, load: $(uptime | sed 's/.*load average: //')"
((differ == 0)) && echo "bench_sweep.sh: the sweep's result files equal the loop's (output.directory aside)"
exit "$differ"
