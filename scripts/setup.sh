#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Installs ddpd's Debian packages (idempotent), builds a Release build into build/ and solves
# the paper's reactor (configs/cstr_paper.yaml) into out/cstr_paper/.
set -euo pipefail
cd "$(dirname "$0")/.."

# clang and libclang-rt-14-dev: the sanitizer and libFuzzer build of scripts/test.sh (in CI) and
# scripts/fuzz.sh; the default build uses g++.
packages=(build-essential cmake pkg-config libeigen3-dev libyaml-cpp-dev libcli11-dev nlohmann-json3-dev
          libspdlog-dev catch2 python3-matplotlib python3-yaml clang libclang-rt-14-dev clang-format)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  sudo=""; [[ $(id -u) -eq 0 ]] || sudo="sudo"
  echo "setup: installing ${missing[*]}"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# DDPD_NATIVE: for this machine's vector ISA (CMakeLists.txt; docs/validation.md, "Build options"); pass
# DDPD_NATIVE=OFF in the environment for a binary that runs on any x86-64. DDPD_STATIC: a
# statically linked build/ddpd (shorter process start); DDPD_STATIC=OFF links the shared libraries.
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release "-DDDPD_NATIVE=${DDPD_NATIVE:-ON}" "-DDDPD_STATIC=${DDPD_STATIC:-ON}"
cmake --build build -j "$(nproc)"
echo "setup: built build/ddpd ($(build/ddpd --version))"

# The main job: the paper's reactor, solved into out/cstr_paper/ (a later run replaces its own
# earlier result there and refuses to touch anything else).
echo "setup: solving the paper's reactor (configs/cstr_paper.yaml)"
build/ddpd solve configs/cstr_paper.yaml -o out/cstr_paper
echo "setup: results in out/cstr_paper/ (result.json, trajectory.csv, gains.csv, feedforward.csv, iterations.csv)"
