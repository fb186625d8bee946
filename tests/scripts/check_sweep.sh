#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# scripts/sweep_delay.sh as a user runs it from their own directory: relative
# config and output paths resolve against the caller's directory, a failed delay makes the exit
# status 1 and is named, one that did not converge makes it 5 and is named, and no other
# script's usage text appears. Usage: check_sweep.sh DDPD SOURCE_DIR
set -uo pipefail
ddpd=$1 source=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0
check() {  # check CONDITION-STATUS WHAT
  if (($1 == 0)); then echo "ok:   $2"; else echo "FAIL: $2"; failures=$((failures + 1)); fi
}
cd "$work" || exit 1
mkdir conf
cp "$source/configs/cstr_paper.yaml" conf/mine.yaml

# 99999 s is 2e6 steps (dt = 0.05), beyond the limit on k: that delay fails, the others are solved.
DDPD=$ddpd "$source/scripts/sweep_delay.sh" conf/mine.yaml "0.1 99999 0.2" -j 2 -o res >out.txt 2>err.txt
status=$?
check $((status != 1)) "exit 1 when a delay fails (exit $status)"
grep -q "delays failed: 99999" err.txt; check $? "the failed delay is named"
[[ -f $work/res/sweep.csv && -f $work/res/tau_0.1/result.json ]]; check $? "res/ is in the caller's directory"
[[ ! -e $source/res ]]; check $? "nothing written under the repository"
[[ $(cut -d, -f1 res/sweep.csv | tr '\n' ' ') == "delay 0.1 0.2 " ]]; check $? "sweep.csv holds the solved delays"

# A stale tau_D/ of an earlier run does not pass for a solved delay; all failed: no usage text.
DDPD=$ddpd "$source/scripts/sweep_delay.sh" conf/mine.yaml "0.1" -o res --set-nothing >out2.txt 2>err2.txt
status=$?
check $((status != 2)) "an unknown option is a usage error (exit $status)"
cp -r res/tau_0.1 res/tau_99999
DDPD=$ddpd "$source/scripts/sweep_delay.sh" conf/mine.yaml "99999" -o res >out3.txt 2>err3.txt
status=$?
check $((status != 1)) "exit 1 when every delay fails (exit $status)"
[[ $(wc -l < res/sweep.csv) == 1 ]]; check $? "a stale res/tau_99999/ is not counted as solved"
! grep -q "summarize.py\|One line per ddpd output folder\|Usage" err3.txt out3.txt; check $? "no other script's usage text"
grep -q "1 of 1 delays failed: 99999" err3.txt; check $? "the failed delay is named when all fail"

# --warm: in order, each from the previous solution; a failure is counted the same way.
DDPD=$ddpd "$source/scripts/sweep_delay.sh" conf/mine.yaml "0.2 99999 0.1" --warm -o warm >out4.txt 2>err4.txt
status=$?
check $((status != 1)) "--warm: exit 1 when a delay fails (exit $status)"
[[ $(cut -d, -f1 warm/sweep.csv | tr '\n' ' ') == "delay 0.2 0.1 " ]]; check $? "--warm: sweep.csv in the caller's directory"

# Every delay written, one not converged (an iteration limit): exit 5, naming it, and its
# tau_D/ counted in sweep.csv.
# (With 13 iterations, 0.1 and 0.5 converge and 0.2 needs one more.)
DDPD=$ddpd "$source/scripts/sweep_delay.sh" conf/mine.yaml "0.1 0.2" -o limit -- --set solver.max_iterations=13 >out5.txt 2>err5.txt
status=$?
check $((status != 5)) "exit 5 when a delay did not converge (exit $status)"
grep -q "1 of 2 delays did not converge: 0.2" err5.txt; check $? "the delay that did not converge is named"
[[ $(cut -d, -f1,5 limit/sweep.csv | tr '\n' ' ') == "delay,status 0.1,converged 0.2,iteration_limit " ]]; check $? "sweep.csv holds both delays and their status"
DDPD=$ddpd "$source/scripts/sweep_delay.sh" conf/mine.yaml "0.5 0.2" --warm -o limit_warm -- --set solver.max_iterations=1 >/dev/null 2>&1
status=$?
check $((status != 5)) "--warm: exit 5 when a delay did not converge (exit $status)"

# All delays solved: exit 0.
DDPD=$ddpd "$source/scripts/sweep_delay.sh" conf/mine.yaml "0.1 0.2" -o ok >/dev/null 2>&1
check $? "exit 0 when every delay is solved"
echo "check_sweep.sh: $failures failure(s)"
((failures == 0))
