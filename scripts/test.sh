#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Builds if needed and runs every test with CTest (build/, Release), then optionally:
#   DDPD_SANITIZE=1  the whole suite again on the instrumented build (clang, ASan + UBSan, -O1;
#                    DDPD_ASAN_DIR, default build-asan; see scripts/build_instrumented.sh)
#   DDPD_FUZZ=1      bounded libFuzzer runs of tests/fuzz on the same build (scripts/fuzz.sh;
#                    DDPD_FUZZ_SECONDS per target, default 10)
# Both default to 1 when CI is set (as CI services do, e.g. CI=true) and to 0 otherwise, so a
# developer's scripts/test.sh stays quick; set them explicitly to override either way.
# Ends with the time each phase took. Arguments are passed to every ctest run.
set -euo pipefail
cd "$(dirname "$0")/.."

in_ci=0
[[ -n ${CI:-} && ${CI} != false && ${CI} != 0 ]] && in_ci=1
sanitize=${DDPD_SANITIZE:-$in_ci}
fuzz=${DDPD_FUZZ:-$in_ci}
asan=${DDPD_ASAN_DIR:-build-asan}

phases=()
phase_start=$(date +%s)
total_start=$phase_start
mark() {  # mark NAME: the phase that just ended
  local now
  now=$(date +%s)
  phases+=("$(printf '%-34s %5d s' "$1" $((now - phase_start)))")
  phase_start=$now
}
summary() {
  local status=$?
  ((${#phases[@]})) || return 0
  echo "test.sh: time per phase:"
  printf '  %s\n' "${phases[@]}"
  printf '  %-34s %5d s%s\n' "total" $(($(date +%s) - total_start)) "$( ((status == 0)) || echo " (FAILED, exit $status)")"
}
trap summary EXIT

[[ -f build/CMakeCache.txt ]] || cmake -S . -B build -DCMAKE_BUILD_TYPE=Release "-DDDPD_NATIVE=${DDPD_NATIVE:-ON}" "-DDDPD_STATIC=${DDPD_STATIC:-ON}"  # as setup.sh
cmake --build build -j "$(nproc)"
mark "build (Release)"
ctest --test-dir build --output-on-failure -j "$(nproc)" "$@"
mark "tests (Release)"

if [[ $sanitize == 1 ]]; then
  DDPD_ASAN_DIR=$asan bash scripts/build_instrumented.sh
  mark "build (clang ASan+UBSan, fuzzers)"
  status=0
  # The two plotting checks (matplotlib drawing dozens of figures from ddpd's files; 30 s and
  # 22 s of the sanitized run) are left to the Release run: what they test is the scripts, and
  # the ddpd runs they make are the CLI tests' runs again. The CI time budget needs the minute.
  skip='^scripts_check_(plot|reproduce|docs)$'
  ctest --test-dir "$asan" --output-on-failure -j "$(nproc)" -E "$skip" "$@" || status=$?
  count=$(ctest --test-dir "$asan" -N -E "$skip" | sed -n 's/^Total Tests: //p')
  mark "tests (ASan+UBSan)"
  if ((status == 0)); then
    echo "test.sh: ASan+UBSan: all $count tests passed in $asan"
  else
    echo "test.sh: ASan+UBSan: FAILED in $asan (ctest exit $status; see the sanitizer reports above)"
    exit "$status"
  fi
fi

if [[ $fuzz == 1 ]]; then
  DDPD_ASAN_DIR=$asan bash scripts/fuzz.sh
  mark "fuzz (${DDPD_FUZZ_SECONDS:-10} s per target)"
fi
