#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# The paper's pendulum experiment (Fan & Theodorou, Section V, figure pend), into one folder:
# Delayed DDP swings up the delayed recurrent network data/pendulum_rnn.json (trained on
# positions only); its control is then run on the true pendulum without feedback and with the
# current-time gains of the visible (position) states; classic DDP (k = 0) on the true
# pendulum is the reference. The same again with the input limited to |u| <= 5 (a swing-up that
# must pump: configs/pendulum_swingup_limited.yaml, configs/pendulum_rnn_swingup_limited.yaml),
# the simulated control saturated at that limit: pend_limited.png.
# Usage: scripts/reproduce_pendulum.sh [OUTPUT_DIR]  (default out/reproduce_pendulum; DDPD=path)
# To retrain the network first: build/ddpd train configs/train_pendulum.yaml (about 8 minutes).
set -euo pipefail
cd "$(dirname "$0")/.."
python=${PYTHON:-/usr/bin/python3}
[[ -x $python ]] || python=python3
out=${1:-out/reproduce_pendulum}
ddpd=${DDPD:-build/ddpd}
[[ -x $ddpd ]] || { echo "reproduce_pendulum.sh: $ddpd not found; run scripts/setup.sh first" >&2; exit 2; }
mkdir -p "$out"
network=configs/pendulum_rnn_swingup.yaml

echo "== Delayed DDP on the network, classic DDP on the true pendulum"
"$ddpd" solve "$network" -q -o "$out/network_ddp"
"$ddpd" solve configs/pendulum_swingup.yaml -q -o "$out/classic_ddp"

echo "== the network's policy on the true pendulum"
"$ddpd" simulate "$network" -q --policy "$out/network_ddp/result.json" -o "$out/true_open_loop" \
  --set simulation.feedback=none
"$ddpd" simulate "$network" -q --policy "$out/network_ddp/result.json" -o "$out/true_position_gains" \
  --set "simulation.feedback={blocks: [0], states: [1, 2]}"

echo "== torque-limited (|u| <= 5, 3 s): network, true pendulum, the network's policy on the true pendulum"
limited=configs/pendulum_rnn_swingup_limited.yaml
"$ddpd" solve "$limited" -q -o "$out/limited_network_ddp"
"$ddpd" solve configs/pendulum_swingup_limited.yaml -q -o "$out/limited_classic_ddp"
"$ddpd" simulate "$limited" -q --policy "$out/limited_network_ddp/result.json" -o "$out/limited_true_open_loop" \
  --set simulation.feedback=none
"$ddpd" simulate "$limited" -q --policy "$out/limited_network_ddp/result.json" -o "$out/limited_true_position_gains" \
  --set "simulation.feedback={blocks: [0], states: [1, 2]}"
# The same without the Gauss-Newton fallback: full DDP then stops at another stationary point of
# the network's problem (J = 203.94 against 170.77), one whose policy the true pendulum follows.
never="solver.regularization.gauss_newton_fallback=never"
"$ddpd" solve "$limited" -q -o "$out/limited_network_ddp_no_fallback" --set "$never"
"$ddpd" simulate "$limited" -q --policy "$out/limited_network_ddp_no_fallback/result.json" \
  -o "$out/limited_no_fallback_true_open_loop" --set simulation.feedback=none --set "$never"
"$ddpd" simulate "$limited" -q --policy "$out/limited_network_ddp_no_fallback/result.json" \
  -o "$out/limited_no_fallback_true_position_gains" --set "$never" \
  --set "simulation.feedback={blocks: [0], states: [1, 2]}"

echo "== figures"
"$python" scripts/plot.py --pendulum "$out/network_ddp" "$out/classic_ddp" "$out/true_open_loop" \
  "$out/true_position_gains" --out "$out/pend.png" --title "Swing-up: learned delayed network vs true pendulum"
"$python" scripts/plot.py --pendulum "$out/limited_network_ddp" "$out/limited_classic_ddp" \
  "$out/limited_true_open_loop" "$out/limited_true_position_gains" --out "$out/pend_limited.png" \
  --title "Torque-limited swing-up (|u| <= 5): learned delayed network vs true pendulum"
"$python" scripts/plot.py "$out/network_ddp" "$out/classic_ddp" "$out/limited_network_ddp" "$out/limited_classic_ddp" >/dev/null

echo "== results"
"$python" scripts/summarize.py "$out"/*/ | tee "$out/summary.txt"
"$python" - "$out" <<'PY' | tee -a "$out/summary.txt"
import csv, json, math, sys
out = sys.argv[1]
def final_error(theta):
    return abs(math.degrees((theta - math.pi + math.pi) % (2 * math.pi) - math.pi))
for name in ("true_open_loop", "true_position_gains", "limited_true_open_loop", "limited_true_position_gains",
             "limited_no_fallback_true_open_loop", "limited_no_fallback_true_position_gains"):
    rows = list(csv.DictReader(open(f"{out}/{name}/samples.csv")))
    cost = json.load(open(f"{out}/{name}/summary.json"))["cost"]["mean"]
    print(f"{name}: final angle error from upright {final_error(float(rows[-1]['x1'])):.2f} deg, cost {cost:.6g}")
for name in ("classic_ddp", "limited_classic_ddp"):
    classic = json.load(open(f"{out}/{name}/result.json"))
    print(f"{name}: final angle error from upright {final_error(classic['trajectory']['x'][-1][0]):.2f} deg, "
          f"cost {classic['summary']['final_cost']:.6g}")
PY
