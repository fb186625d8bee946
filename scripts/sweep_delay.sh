#!/usr/bin/env bash
# Solves one config over a list of delays (via --set model.delay=...), in parallel, and
# collects one summary CSV: delay,k,final_cost,iterations,status,solve_time_s.
#
# Usage: scripts/sweep_delay.sh CONFIG "DELAY DELAY ..." [-j JOBS] [--warm] [-o OUTPUT_DIR] [-- EXTRA ARGS]
#   e.g. scripts/sweep_delay.sh configs/cstr_paper.yaml "0 0.1 0.2 0.3 0.4 0.5" -j 2
# Writes OUTPUT_DIR/tau_<delay>/ per job and OUTPUT_DIR/sweep.csv (default out/sweep_<config>).
# Uses GNU parallel when installed, else xargs -P. --warm runs the delays one after another
# in the given order, each warm-started from the previous solution (the problem is not convex:
# neighbours often lead to a better local minimum). DDPD=path/to/ddpd overrides build/ddpd.
set -euo pipefail
cd "$(dirname "$0")/.."
# Debian's python3-matplotlib is installed for /usr/bin/python3 (not for a pyenv/venv python).
python=${PYTHON:-/usr/bin/python3}
[[ -x $python ]] || python=python3
usage() { sed -n '2,11p' "$0" | sed 's/^# \{0,1\}//' >&2; exit 2; }
(($# >= 2)) || usage
config=$1 delays=$2
shift 2
jobs=$(nproc) out="" warm=0
while (($#)); do
  case $1 in
    -j) jobs=$2; shift 2 ;;
    --warm) warm=1; shift ;;
    -o) out=$2; shift 2 ;;
    --) shift; break ;;
    *) usage ;;
  esac
done
extra=("$@")
ddpd=${DDPD:-build/ddpd}
[[ -x $ddpd ]] || { echo "sweep_delay.sh: $ddpd not found; run scripts/setup.sh first" >&2; exit 2; }
[[ -f $config ]] || { echo "sweep_delay.sh: no config $config" >&2; exit 2; }
out=${out:-out/sweep_$(basename "$config" .yaml)}
mkdir -p "$out"

# One line per job: the delay. Each job runs: ddpd solve CONFIG -q --set model.delay=D -o OUT/tau_D.
export DDPD_BIN=$ddpd SWEEP_CONFIG=$config SWEEP_OUT=$out
export SWEEP_EXTRA="${extra[*]:-}"
run_one() {
  # shellcheck disable=SC2086
  "$DDPD_BIN" solve "$SWEEP_CONFIG" -q --set "model.delay=$1" -o "$SWEEP_OUT/tau_$1" $SWEEP_EXTRA ||
    echo "sweep_delay.sh: delay $1 failed (exit $?)" >&2
}
export -f run_one
if ((warm)); then
  previous=""
  for d in $delays; do
    start=()
    [[ -n $previous ]] && start=(--set "initial_controls.file=$previous/trajectory.csv")
    # shellcheck disable=SC2086
    if "$ddpd" solve "$config" -q --set "model.delay=$d" "${start[@]}" -o "$out/tau_$d" $SWEEP_EXTRA; then
      previous=$out/tau_$d
    else
      echo "sweep_delay.sh: delay $d failed (exit $?)" >&2
    fi
  done
elif command -v parallel >/dev/null 2>&1 && parallel --version 2>/dev/null | grep -q GNU; then
  printf '%s\n' $delays | parallel -j "$jobs" run_one {}
else
  printf '%s\n' $delays | xargs -P "$jobs" -I{} bash -c 'run_one "$@"' _ {}
fi

dirs=()
for d in $delays; do [[ -f $out/tau_$d/result.json ]] && dirs+=("$out/tau_$d"); done
"$python" scripts/summarize.py --sweep "${dirs[@]}" > "$out/sweep.csv"
echo "sweep_delay.sh: wrote $out/sweep.csv (${#dirs[@]} of $(wc -w <<<"$delays") delays solved)"
column -s, -t < "$out/sweep.csv" 2>/dev/null || cat "$out/sweep.csv"
