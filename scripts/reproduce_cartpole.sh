#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# The paper's cart-pole network experiment (Fan & Theodorou, conclusion: "a neural network
# trained to model an inverted cart-pole system"), into one folder: Delayed DDP swings up the
# delayed recurrent network data/cartpole_rnn.json (k = 3, trained on the cart's and the pole
# tip's positions only, configs/train_cartpole.yaml); its control then runs on the true
# cart-pole (the plant recorded in the weights file) without feedback and with the current-time
# gains of the visible (position) states, with the network observer and all gains (hidden units
# included: simulation.observer: network), and with `ddpd mpc` (the network re-solved from the
# observer's window at every step, shrinking horizon, 3 iterations per re-solve); classic DDP
# (k = 0) on the true cart-pole is the reference. Prints the final pole angle error from upright and the cart position of each, and
# the network's validation RMSE; figure cartpole.png.
# Usage: scripts/reproduce_cartpole.sh [OUTPUT_DIR]  (default out/reproduce_cartpole; DDPD=path)
# To retrain the network first: build/ddpd train configs/train_cartpole.yaml -o data/cartpole_rnn.json
set -euo pipefail
cd "$(dirname "$0")/.."
python=${PYTHON:-/usr/bin/python3}
[[ -x $python ]] || python=python3
out=${1:-out/reproduce_cartpole}
ddpd=${DDPD:-build/ddpd}
[[ -x $ddpd ]] || { echo "reproduce_cartpole.sh: $ddpd not found; run scripts/setup.sh first" >&2; exit 2; }
mkdir -p "$out"
network=configs/cartpole_rnn_swingup.yaml

echo "== Delayed DDP on the network, classic DDP on the true cart-pole"
"$ddpd" solve "$network" -q -o "$out/network_ddp"
"$ddpd" solve configs/cartpole_swingup.yaml -q -o "$out/classic_ddp"

echo "== the network's policy on the true cart-pole"
"$ddpd" simulate "$network" -q --policy "$out/network_ddp/result.json" -o "$out/true_open_loop" \
  --set simulation.feedback=none
"$ddpd" simulate "$network" -q --policy "$out/network_ddp/result.json" -o "$out/true_position_gains" \
  --set "simulation.feedback={blocks: [0], states: [1, 2, 3]}"

"$ddpd" simulate "$network" -q --policy "$out/network_ddp/result.json" -o "$out/true_observer_all_gains" \
  --set simulation.feedback=all --set simulation.observer=network
"$ddpd" mpc "$network" -q -o "$out/true_mpc" \
  --set "mpc={shrinking: true, max_iterations: 3, samples: 1, seed: 0, noise: 0}"
# One iteration per re-solve stays nearer the first plan and its gains (measured: 3.5 deg
# against 36.6 deg with 3 and 53.4 deg with 10 iterations; it is also the more fragile: with
# noise 0.01, 10 samples, 19 deg mean and 69 deg max).
"$ddpd" mpc "$network" -q -o "$out/true_mpc_1_iteration" \
  --set "mpc={shrinking: true, max_iterations: 1, samples: 1, seed: 0, noise: 0}"

echo "== figure"
"$python" scripts/plot.py --cartpole "$out/network_ddp" "$out/classic_ddp" "$out/true_open_loop" \
  "$out/true_position_gains" --out "$out/cartpole.png" \
  --title "Cart-pole swing-up: learned delayed network vs true cart-pole"

echo "== results"
"$python" - "$out" data/cartpole_rnn.json <<'PY' | tee "$out/summary.txt"
import csv, json, math, sys
out, weights = sys.argv[1], sys.argv[2]
def angle_error(theta):
    return abs(math.degrees((theta - math.pi + math.pi) % (2 * math.pi) - math.pi))
record = json.load(open(weights))["training"]
print(f"network: validation RMSE {record['validation_rmse']:.4g} (visible states, {record['steps']}-step open-loop "
      f"rollouts from rest), kept epoch {record['kept_epoch']} of {record['epochs']}")
for name in ("network_ddp", "classic_ddp"):
    r = json.load(open(f"{out}/{name}/result.json"))
    s = r["summary"]
    print(f"{name}: status {s['status']} after {s['iterations']} iterations, cost {s['final_cost']:.6g}")
net = json.load(open(f"{out}/network_ddp/result.json"))
x = net["trajectory"]["x"][-1]
scale = net["problem"]["observation"]["plant"]["position_scale"]
print(f"network_ddp (the network's own prediction): pole {angle_error(math.atan2(x[1], -x[2])):.2f} deg from upright, "
      f"cart at {x[0] / scale:+.3f} m")
classic = json.load(open(f"{out}/classic_ddp/result.json"))["trajectory"]["x"][-1]
print(f"classic_ddp (true cart-pole): pole {angle_error(classic[1]):.2f} deg from upright, cart at {classic[0]:+.3f} m")
for name in ("true_open_loop", "true_position_gains", "true_observer_all_gains", "true_mpc",
             "true_mpc_1_iteration"):
    rows = list(csv.DictReader(open(f"{out}/{name}/samples.csv")))
    last = rows[-1]
    print(f"{name} (true cart-pole, t = {float(last['t']):.2f} s): pole {angle_error(float(last['x2'])):.2f} deg from "
          f"upright, cart at {float(last['x1']):+.3f} m, max |u| {max(abs(float(r['u1'])) for r in rows if r['u1']):.2f} N")
PY
