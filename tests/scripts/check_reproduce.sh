#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# scripts/reproduce_cstr.sh writes every folder's figures: each solve folder
# has states.png, controls.png, cost.png; each simulate folder samples.png, stats.png,
# controls.png. Usage: check_reproduce.sh DDPD SOURCE_DIR
set -uo pipefail
ddpd=$1 source=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
DDPD=$ddpd "$source/scripts/reproduce_cstr.sh" "$work/r" >"$work/log.txt" 2>&1 || { cat "$work/log.txt"; exit 1; }
failures=0 folders=0
for dir in "$work"/r/*/; do
  folders=$((folders + 1))
  if [[ -f $dir/result.json ]]; then pngs="states controls cost"; else pngs="samples stats controls"; fi
  for png in $pngs; do
    if [[ -s $dir/$png.png ]]; then echo "ok:   $(basename "$dir")/$png.png"; else
      echo "FAIL: $(basename "$dir")/$png.png missing"; failures=$((failures + 1)); fi
  done
done
((folders == 8)) || { echo "FAIL: expected 8 folders, found $folders"; failures=$((failures + 1)); }
echo "check_reproduce.sh: $failures failure(s) over $folders folders"
((failures == 0))
