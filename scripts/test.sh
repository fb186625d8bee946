#!/usr/bin/env bash
# Builds if needed and runs every test with CTest.
# DDPD_SANITIZE=1 also builds an ASan+UBSan build (DDPD_ASAN_DIR, default build-asan) and runs
# the whole suite on it. It is opt-in, not part of CI: on a 2-core machine the sanitizer build
# alone measured 812 s (the suite on it 28 s), which would take .ci/run past 15 minutes.
# Not covered there: test_no_allocation and test_rnn_models replace malloc with glibc's
# __libc_* entry points (tests/malloc_counter.hpp), which crashes under ASan's allocator, so
# their test discovery finds no tests; the summary line says how many tests did run.
set -euo pipefail
cd "$(dirname "$0")/.."
[[ -f build/CMakeCache.txt ]] || cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j "$(nproc)"
ctest --test-dir build --output-on-failure -j "$(nproc)" "$@"

if [[ ${DDPD_SANITIZE:-0} == 1 ]]; then
  asan=${DDPD_ASAN_DIR:-build-asan}
  start=$(date +%s)
  # -fno-sanitize-recover: any undefined behaviour aborts the test that hit it (UBSan would
  # otherwise only print).
  flags="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
  cmake -S . -B "$asan" -DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_CXX_FLAGS=$flags" \
    "-DCMAKE_EXE_LINKER_FLAGS=-fsanitize=address,undefined" >/dev/null
  cmake --build "$asan" -j "$(nproc)"
  status=0
  ctest --test-dir "$asan" --output-on-failure -j "$(nproc)" "$@" || status=$?
  count=$(ctest --test-dir "$asan" -N | sed -n 's/^Total Tests: //p')
  if ((status == 0)); then
    echo "test.sh: ASan+UBSan: all $count tests passed in $asan ($(( $(date +%s) - start )) s;" \
         "test_no_allocation and test_rnn_models not covered)"
  else
    echo "test.sh: ASan+UBSan: FAILED in $asan (ctest exit $status; see the sanitizer reports above)"
    exit "$status"
  fi
fi
