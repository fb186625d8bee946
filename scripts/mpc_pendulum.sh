#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# MPC on the pendulum: the network swing-up (configs/pendulum_rnn_swingup.yaml,
# policy solved on data/pendulum_rnn.json) run on mismatched true pendulums (damping 0.05;
# length 1.1; mass 0.05; each with the others at their defaults), without noise and with
# sigma = 0.2 (20 samples, seed 0): open loop, the paper's position gains (current-time gains of
# the two visible states), the network observer with all gains (simulation.observer: network:
# visible states replaced by the measurement; kalman: the Kalman filter on the window), and
# `ddpd mpc` with the network and each observer (shrinking horizon, 3 iterations per re-solve).
# Prints the final angle from upright.
# Usage: scripts/mpc_pendulum.sh [OUTPUT_DIR]  (default out/mpc_pendulum; DDPD=path; SAMPLES=20)
set -euo pipefail
cd "$(dirname "$0")/.."
python=${PYTHON:-/usr/bin/python3}
[[ -x $python ]] || python=python3
out=${1:-out/mpc_pendulum}
ddpd=${DDPD:-build/ddpd}
samples=${SAMPLES:-20}
[[ -x $ddpd ]] || { echo "mpc_pendulum.sh: $ddpd not found; run scripts/setup.sh first" >&2; exit 2; }
mkdir -p "$out"
cfg=configs/pendulum_rnn_swingup.yaml
# No rm of earlier runs: ddpd replaces a directory holding its own earlier result and refuses
# one holding anything else, so a file of yours in OUTPUT_DIR is never deleted.
"$ddpd" solve $cfg -q -o "$out/solve"
echo "uptime: $(uptime | sed 's/.*load/load/')"
for plant in damping length mass; do
  case $plant in
    damping) p="damping: 0.05" ;;
    length) p="length: 1.1" ;;
    mass) p="mass: 0.05" ;;
  esac
  for sigma in 0 0.2; do
    n=1; [[ $sigma == 0 ]] || n=$samples
    tag="${plant}_s$sigma"
    sim=(--set "simulation.plant.model={type: pendulum, dt: 0.02, $p}" --set simulation.noise=$sigma
         --set simulation.samples=$n --set simulation.seed=0)
    "$ddpd" simulate $cfg -q --policy "$out/solve/result.json" -o "$out/${tag/_s/_open_s}" "${sim[@]}" \
      --set simulation.feedback=none
    "$ddpd" simulate $cfg -q --policy "$out/solve/result.json" -o "$out/${tag/_s/_pos_s}" "${sim[@]}" \
      --set "simulation.feedback={blocks: [0], states: [1, 2]}"
    "$ddpd" simulate $cfg -q --policy "$out/solve/result.json" -o "$out/${tag/_s/_obs_s}" "${sim[@]}" \
      --set simulation.feedback=all --set simulation.observer=network
    "$ddpd" simulate $cfg -q --policy "$out/solve/result.json" -o "$out/${tag/_s/_kf_s}" "${sim[@]}" \
      --set simulation.feedback=all --set simulation.observer=kalman
    for observer in network kalman; do
      dir="$out/${tag/_s/_mpc_s}"; [[ $observer == network ]] || dir="$out/${tag/_s/_mpckf_s}"
      "$ddpd" mpc $cfg -q -o "$dir" --set "mpc={shrinking: true, max_iterations: 3, samples: $n,
        seed: 0, noise: $sigma, observer: $observer,
        plant: {model: {type: pendulum, dt: 0.02, $p}, initial_state: [0, 0]}}"
    done
    echo
    echo "plant $p, sigma = $sigma ($n sample(s))"
    "$python" scripts/mpc_table.py angle "open loop=$out/${tag/_s/_open_s}" \
      "position gains (paper)=$out/${tag/_s/_pos_s}" \
      "observer network + all gains=$out/${tag/_s/_obs_s}" \
      "observer kalman + all gains=$out/${tag/_s/_kf_s}" \
      "mpc, observer network=$out/${tag/_s/_mpc_s}" "mpc, observer kalman=$out/${tag/_s/_mpckf_s}"
  done
done
