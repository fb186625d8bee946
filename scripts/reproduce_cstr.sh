#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Regenerates the paper's CSTR experiments (Fan & Theodorou, Section IV) into one folder:
#   1. uncontrolled vs Delayed-DDP-controlled states, controls, cost per iteration
#      (figures twotank1, twotank2), for full DDP and for the paper's iLQR alpha = 0.4 run;
#   2. classic DDP: solved with tau = 0, its open-loop control run on the tau = 0.5 plant,
#      next to Delayed DDP on the same plant (figure delaycompare), with both costs;
#   3. sigma = 0.01 process noise, 100 samples, without and with the feedback gains
#      (figure delaynoise).
# Usage: scripts/reproduce_cstr.sh [OUTPUT_DIR]   (default out/reproduce_cstr; DDPD=path/to/ddpd)
set -euo pipefail
cd "$(dirname "$0")/.."
# Debian's python3-matplotlib is installed for /usr/bin/python3 (not for a pyenv/venv python).
python=${PYTHON:-/usr/bin/python3}
[[ -x $python ]] || python=python3
out=${1:-out/reproduce_cstr}
ddpd=${DDPD:-build/ddpd}
[[ -x $ddpd ]] || { echo "reproduce_cstr.sh: $ddpd not found; run scripts/setup.sh first" >&2; exit 2; }
mkdir -p "$out"
paper=configs/cstr_paper.yaml

echo "== 1. uncontrolled vs Delayed DDP (tau = 0.5 s, k = 10)"
"$ddpd" solve "$paper" -q --set solver.max_iterations=0 -o "$out/uncontrolled"
"$ddpd" solve "$paper" -q -o "$out/delayed_ddp"
"$ddpd" solve configs/cstr_paper_ilqr_fixed.yaml -q -o "$out/delayed_ilqr_fixed"

echo "== 2. classic DDP (tau = 0) on the delayed plant"
"$ddpd" solve configs/cstr_nodelay.yaml -q -o "$out/classic_ddp"
# The tau = 0 policy on its own config, with the tau = 0.5 reactor as the plant: the same plant
# and cost (the same weights over the plant's window) as Delayed DDP, no noise.
delayed_plant='simulation.plant={model: {type: cstr, dt: 0.05, delay: 0.5}, initial_state: [0.15, -0.03, 0.1, 0.0]}'
"$ddpd" simulate configs/cstr_nodelay.yaml -q --policy "$out/classic_ddp/result.json" -o "$out/classic_open_loop_on_delayed_plant" \
  --set "$delayed_plant" --set simulation.samples=1 --set simulation.noise=0 --set simulation.feedback=none
"$ddpd" simulate configs/cstr_nodelay.yaml -q --policy "$out/classic_ddp/result.json" -o "$out/classic_feedback_on_delayed_plant" \
  --set "$delayed_plant" --set simulation.samples=1 --set simulation.noise=0 --set simulation.feedback=all

echo "== 3. process noise sigma = 0.01, 100 samples, without and with feedback"
"$ddpd" simulate "$paper" -q --policy "$out/delayed_ddp/result.json" -o "$out/noise_open_loop" \
  --set simulation.feedback=none
"$ddpd" simulate "$paper" -q --policy "$out/delayed_ddp/result.json" -o "$out/noise_feedback" \
  --set simulation.feedback=all

echo "== figures"
# Every folder gets its figures (solve: states, controls, cost; simulate: samples, stats, controls).
"$python" scripts/plot.py "$out"/uncontrolled "$out"/delayed_ddp "$out"/delayed_ilqr_fixed "$out"/classic_ddp \
  "$out"/classic_open_loop_on_delayed_plant "$out"/classic_feedback_on_delayed_plant \
  "$out"/noise_open_loop "$out"/noise_feedback >/dev/null
"$python" scripts/plot.py --overlay "$out/uncontrolled=no control" "$out/delayed_ddp=Delayed DDP" \
  --out "$out/twotank1_uncontrolled_vs_delayed_ddp.png" --title "CSTR, tau = 0.5 s: uncontrolled vs Delayed DDP"
"$python" scripts/plot.py --overlay "$out/classic_ddp=classic DDP on tau = 0 plant" \
  "$out/classic_open_loop_on_delayed_plant=classic DDP control on tau = 0.5 plant" \
  "$out/delayed_ddp=Delayed DDP on tau = 0.5 plant" \
  --out "$out/delaycompare.png" --title "Classic DDP (tau = 0) vs Delayed DDP on the delayed plant"
ls "$out"/*.png "$out"/*/*.png | sed 's/^/  /'

echo "== results"
"$python" scripts/summarize.py "$out"/*/ | tee "$out/summary.txt"
