#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Before/after timing of two ddpd binaries on the same machine in one run: for each config,
# ROUNDS rounds alternate `A bench` and `B bench` (REPEAT solves each), so that load changes
# hit both alike. Prints per config the median over rounds of each binary's median solve time,
# backward-pass time and the ratio A/B; writes OUT/compare.csv.
# Usage: scripts/bench_compare.sh BINARY_A BINARY_B [CONFIG...]
#   default configs: configs/cstr_paper.yaml configs/cstr_luus_fine.yaml
#   ROUNDS (default 5), REPEAT (default 20; 2 for configs whose solve takes over 0.5 s), OUT
#   (default out/bench_compare). Both binaries must read the same config keys.
# MODE=process times the whole process instead: `ddpd solve CONFIG -q -o OUT/run` (start, config,
# solve, writing every output file), REPEAT runs per round (default 20; 2 above 0.5 s), reporting
# per config the medians of wall time, CPU time (user + sys) and peak memory (max RSS) and the
# ratios A/B; rounds in OUT/process.csv.
set -euo pipefail
cd "$(dirname "$0")/.."
[[ $# -ge 2 ]] || { sed -n '2,9p' "$0" >&2; exit 2; }
a=$1 b=$2
shift 2
configs=("$@")
[[ ${#configs[@]} -gt 0 ]] || configs=(configs/cstr_paper.yaml configs/cstr_luus_fine.yaml)
rounds=${ROUNDS:-5}
out=${OUT:-out/bench_compare}
for bin in "$a" "$b"; do [[ -x $bin ]] || { echo "bench_compare.sh: $bin is not executable" >&2; exit 2; }; done
mkdir -p "$out"
# The runs' own files (results, timings) go to a scratch directory removed at the end: nothing
# of the user's in OUT is replaced or deleted but compare.csv / process.csv.
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
median() { sort -g | awk '{v[NR] = $1} END {print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2}'; }

if [[ ${MODE:-bench} == process ]]; then
  TIMEFORMAT='%3R %3U %3S'
  csv=$out/process.csv
  echo "config,binary,round,wall_s,cpu_s,max_rss_kb" > "$csv"
  for config in "${configs[@]}"; do
    repeat=${REPEAT:-}
    if [[ -z $repeat ]]; then  # one probe run decides how many fit in a round
      /usr/bin/time -f "%e" -o "$scratch/probe.txt" "$a" solve "$config" -q -o "$scratch/run" >/dev/null
      repeat=$(awk '{print ($1 > 0.5) ? 2 : 20}' "$scratch/probe.txt")
    fi
    for ((round = 1; round <= rounds; ++round)); do
      for side in A B; do
        bin=$a
        [[ $side == B ]] && bin=$b
        for ((r = 0; r < repeat; ++r)); do
          # bash's time for wall and CPU to the millisecond (GNU time prints 10 ms), GNU time
          # for the peak memory.
          { time /usr/bin/time -f "%M" -o "$scratch/rss.txt" "$bin" solve "$config" -q -o "$scratch/run" >/dev/null; } \
            2> "$scratch/time.txt"
          awk -v c="$config" -v s="$side" -v r="$round" -v rss="$(cat "$scratch/rss.txt")" \
            '{print c "," s "," r "," $1 "," $2 + $3 "," rss}' "$scratch/time.txt" >> "$csv"
        done
      done
    done
    pick() { awk -F, -v c="$config" -v s="$1" -v f="$2" '$1 == c && $2 == s {print $f}' "$csv" | median; }
    wa=$(pick A 4) wb=$(pick B 4) ca=$(pick A 5) cb=$(pick B 5) ma=$(pick A 6) mb=$(pick B 6)
    printf '%s (whole process, %d runs each): wall A %.1f ms, B %.1f ms (A/B %.2fx); CPU A %.1f ms, B %.1f ms (A/B %.2fx); max RSS A %.1f MB, B %.1f MB (A/B %.2fx)\n' \
      "$config" "$((rounds * repeat))" "$(awk -v v="$wa" 'BEGIN {print 1e3 * v}')" "$(awk -v v="$wb" 'BEGIN {print 1e3 * v}')" \
      "$(awk -v x="$wa" -v y="$wb" 'BEGIN {print (y > 0) ? x / y : 0}')" \
      "$(awk -v v="$ca" 'BEGIN {print 1e3 * v}')" "$(awk -v v="$cb" 'BEGIN {print 1e3 * v}')" \
      "$(awk -v x="$ca" -v y="$cb" 'BEGIN {print (y > 0) ? x / y : 0}')" \
      "$(awk -v v="$ma" 'BEGIN {print v / 1024}')" "$(awk -v v="$mb" 'BEGIN {print v / 1024}')" \
      "$(awk -v x="$ma" -v y="$mb" 'BEGIN {print x / y}')"
  done
  echo "bench_compare.sh: rounds in $csv (A = $a, B = $b; load: $(uptime | sed 's/.*load average: //'))"
  exit 0
fi

csv=$out/compare.csv
echo "config,binary,round,iterations,backward_passes,solve_s,backward_s" > "$csv"

for config in "${configs[@]}"; do
  repeat=${REPEAT:-}
  if [[ -z $repeat ]]; then  # one probe solve decides how many fit in a round
    "$a" bench "$config" --repeat 1 --csv "$scratch/probe.csv" >/dev/null
    solve=$(awk -F, '$1 == "median" {print $11}' "$scratch/probe.csv")
    repeat=$(awk -v s="$solve" 'BEGIN {print (s > 0.5) ? 2 : 20}')
  fi
  for ((round = 1; round <= rounds; ++round)); do
    for side in A B; do
      bin=$a
      [[ $side == B ]] && bin=$b
      "$bin" bench "$config" --repeat "$repeat" --csv "$scratch/point.csv" >/dev/null
      awk -F, -v c="$config" -v s="$side" -v r="$round" \
        '$1 == "median" {print c "," s "," r "," $8 "," $9 "," $11 "," $13}' "$scratch/point.csv" >> "$csv"
    done
  done
  pick() { awk -F, -v c="$config" -v s="$1" -v f="$2" '$1 == c && $2 == s {print $f}' "$csv" | median; }
  sa=$(pick A 6) sb=$(pick B 6) ba=$(pick A 7) bb=$(pick B 7)
  ia=$(pick A 4) ib=$(pick B 4)
  printf '%s: A %.3f ms (%s iterations), B %.3f ms (%s iterations): solve A/B = %.2fx; backward passes A %.3f ms, B %.3f ms: A/B = %.2fx\n' \
    "$config" "$(awk -v v="$sa" 'BEGIN {print 1e3 * v}')" "$ia" "$(awk -v v="$sb" 'BEGIN {print 1e3 * v}')" "$ib" \
    "$(awk -v x="$sa" -v y="$sb" 'BEGIN {print x / y}')" "$(awk -v v="$ba" 'BEGIN {print 1e3 * v}')" \
    "$(awk -v v="$bb" 'BEGIN {print 1e3 * v}')" "$(awk -v x="$ba" -v y="$bb" 'BEGIN {print x / y}')"
done
echo "bench_compare.sh: rounds in $csv (A = $a, B = $b)"
