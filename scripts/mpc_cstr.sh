#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# MPC on the CSTR: the paper config (configs/cstr_paper.yaml) at sigma = 0.05, 100
# samples, seed 1 (the same noise realisations in every run): open loop, `simulate` with all
# gains, and `ddpd mpc` with a shrinking horizon (= the remaining steps), 2 iterations per
# re-solve. Prints mean cost, final-state error and diverged samples.
# Usage: scripts/mpc_cstr.sh [OUTPUT_DIR]  (default out/mpc_cstr; DDPD=path to the binary)
set -euo pipefail
cd "$(dirname "$0")/.."
python=${PYTHON:-/usr/bin/python3}
[[ -x $python ]] || python=python3
out=${1:-out/mpc_cstr}
ddpd=${DDPD:-build/ddpd}
[[ -x $ddpd ]] || { echo "mpc_cstr.sh: $ddpd not found; run scripts/setup.sh first" >&2; exit 2; }
mkdir -p "$out"
cfg=configs/cstr_paper.yaml
noise="--set simulation.noise=0.05 --set simulation.samples=100 --set simulation.seed=1"
# No rm of earlier runs: ddpd replaces a directory holding its own earlier result and refuses
# one holding anything else, so a file of yours in OUTPUT_DIR is never deleted.
"$ddpd" solve $cfg -q -o "$out/solve"
"$ddpd" simulate $cfg -q --policy "$out/solve/result.json" -o "$out/open_loop" $noise --set simulation.feedback=none
"$ddpd" simulate $cfg -q --policy "$out/solve/result.json" -o "$out/all_gains" $noise --set simulation.feedback=all
"$ddpd" mpc $cfg -q -o "$out/mpc" \
  --set "mpc={shrinking: true, max_iterations: 2, noise: 0.05, samples: 100, seed: 1}"
echo "CSTR paper config, sigma = 0.05, 100 samples, seed 1 (uptime: $(uptime | sed 's/.*load/load/'))"
"$python" scripts/mpc_table.py cstr "open loop=$out/open_loop" "simulate, all gains=$out/all_gains" \
  "mpc (shrinking, 2 it/step)=$out/mpc"
