#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Solves one config over a list of delays (via --set model.delay=...), in parallel, and
# collects one summary CSV: delay,k,final_cost,iterations,status,solve_time_s.
#
# Usage: scripts/sweep_delay.sh CONFIG "DELAY DELAY ..." [-j JOBS] [--warm] [-o OUTPUT_DIR] [-- EXTRA ARGS]
#   e.g. scripts/sweep_delay.sh configs/cstr_paper.yaml "0 0.1 0.2 0.3 0.4 0.5" -j 2
# Writes OUTPUT_DIR/tau_<delay>/ per job and OUTPUT_DIR/sweep.csv (default out/sweep_<config>).
# CONFIG, OUTPUT_DIR and DDPD are relative to the current directory. Exits 1 (naming them) if
# any delay failed (sweep.csv then holds the delays that were written), else 5 (naming them)
# if a written delay did not converge (status iteration_limit or stalled), else 0.
# One ddpd process per delay: the path for several machines or a job scheduler (docs/getting-started.md,
# "Scripts", has a Slurm array). On one machine `ddpd sweep CONFIG --param model.delay --values LIST -o DIR`
# solves every delay in one process (about 2x faster over 21 paper-CSTR delays, scripts/bench_sweep.sh);
# this script keeps its own layout (tau_D/, sweep.csv with delay,k,...) for the scripts that read it.
# Uses GNU parallel when installed, else xargs -P. --warm runs the delays one after another
# in the given order, each warm-started from the previous solution (the problem is not convex:
# neighbours often lead to a better local minimum). DDPD=path/to/ddpd overrides build/ddpd.
set -euo pipefail
# The repository (for build/ddpd and summarize.py); the caller's paths stay as given.
root=$(cd "$(dirname "$0")/.." && pwd)
# Debian's python3-matplotlib is installed for /usr/bin/python3 (not for a pyenv/venv python).
python=${PYTHON:-/usr/bin/python3}
[[ -x $python ]] || python=python3
usage() { sed -n '2,19p' "$0" | sed 's/^# \{0,1\}//' >&2; exit 2; }
(($# >= 2)) || usage
config=$1 delays=$2
shift 2
jobs=$(nproc) out="" warm=0
while (($#)); do
  case $1 in
    -j) (($# >= 2)) || usage; jobs=$2; shift 2 ;;
    --warm) warm=1; shift ;;
    -o) (($# >= 2)) || usage; out=$2; shift 2 ;;
    --) shift; break ;;
    *) echo "sweep_delay.sh: unknown option $1" >&2; usage ;;
  esac
done
extra=("$@")
ddpd=${DDPD:-$root/build/ddpd}
[[ -x $ddpd ]] || { echo "sweep_delay.sh: $ddpd not found; run scripts/setup.sh first" >&2; exit 2; }
[[ -f $config ]] || { echo "sweep_delay.sh: no config $config (relative to $(pwd))" >&2; exit 2; }
[[ -n ${delays// /} ]] || { echo "sweep_delay.sh: no delays given" >&2; exit 2; }
out=${out:-out/sweep_$(basename "$config" .yaml)}
mkdir -p "$out"
# Each job's exit status, kept outside the output folder (an old tau_D/ of an earlier run must
# not pass for a solved delay).
status_dir=$(mktemp -d)
trap 'rm -rf "$status_dir"' EXIT

# One line per job: the delay. Each job runs: ddpd solve CONFIG -q --set model.delay=D -o OUT/tau_D.
export DDPD_BIN=$ddpd SWEEP_CONFIG=$config SWEEP_OUT=$out SWEEP_STATUS=$status_dir
export SWEEP_EXTRA="${extra[*]:-}"
run_one() {
  local rc=0
  # shellcheck disable=SC2086
  "$DDPD_BIN" solve "$SWEEP_CONFIG" -q --set "model.delay=$1" -o "$SWEEP_OUT/tau_$1" $SWEEP_EXTRA || rc=$?
  echo "$rc" > "$SWEEP_STATUS/$1"
  # 5: written, but the solve did not converge (counted below from sweep.csv's status)
  ((rc == 0 || rc == 5)) || echo "sweep_delay.sh: delay $1 failed (ddpd exit $rc)" >&2
  return 0
}
export -f run_one
if ((warm)); then
  previous=""
  for d in $delays; do
    start=()
    [[ -n $previous ]] && start=(--set "initial_controls.file=$previous/trajectory.csv")
    rc=0
    # shellcheck disable=SC2086
    "$ddpd" solve "$config" -q --set "model.delay=$d" "${start[@]}" -o "$out/tau_$d" $SWEEP_EXTRA || rc=$?
    echo "$rc" > "$status_dir/$d"
    if ((rc == 0 || rc == 5)); then
      previous=$out/tau_$d
    else
      echo "sweep_delay.sh: delay $d failed (ddpd exit $rc)" >&2
    fi
  done
elif command -v parallel >/dev/null 2>&1 && parallel --version 2>/dev/null | grep -q GNU; then
  printf '%s\n' $delays | parallel -j "$jobs" run_one {}
else
  printf '%s\n' $delays | xargs -P "$jobs" -I{} bash -c 'run_one "$@"' _ {}
fi

dirs=() failed=()
for d in $delays; do
  case $(cat "$status_dir/$d" 2>/dev/null) in
    0 | 5) dirs+=("$out/tau_$d") ;;
    *) failed+=("$d") ;;
  esac
done
if ((${#dirs[@]})); then
  "$python" "$root/scripts/summarize.py" --sweep "${dirs[@]}" > "$out/sweep.csv"
else
  echo "delay,k,final_cost,iterations,status,solve_time_s" > "$out/sweep.csv"
fi
echo "sweep_delay.sh: wrote $out/sweep.csv (${#dirs[@]} of $(wc -w <<<"$delays") delays solved)"
column -s, -t < "$out/sweep.csv" 2>/dev/null || cat "$out/sweep.csv"
if ((${#failed[@]})); then
  echo "sweep_delay.sh: ${#failed[@]} of $(wc -w <<<"$delays") delays failed: ${failed[*]} (see the errors above)" >&2
  exit 1
fi
# Written but not converged (by the status column, whatever ddpd solve's exit status was).
not_converged=$(awk -F, 'NR > 1 && $5 != "converged" {printf "%s%s", sep, $1; sep = " "}' "$out/sweep.csv")
if [[ -n $not_converged ]]; then
  echo "sweep_delay.sh: $(wc -w <<<"$not_converged") of $(wc -w <<<"$delays") delays did not converge: $not_converged (see sweep.csv's status)" >&2
  exit 5
fi
