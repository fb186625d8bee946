#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Configures and builds the instrumented build shared by the sanitized test run (scripts/test.sh
# with DDPD_SANITIZE=1) and the fuzzers (scripts/fuzz.sh): clang, ASan + UBSan, libFuzzer
# coverage and the tests/fuzz targets (-DDDPD_FUZZ=ON), into DDPD_ASAN_DIR (default build-asan).
# Arguments: the targets to build (default: all).
#
# The tests' own sources are compiled at -O0 with ASan only (tests/CMakeLists.txt says why).
# -O1 and line tables only: the full RelWithDebInfo (-O2 -g) sanitizer build measured 812 s on
# 2 cores, too slow for CI; -O1 keeps ASan's reports exact (no inlining across the report) and
# the stack traces still name file:line. One build serves both uses, so CI compiles the code
# under sanitizers once. Both scripts configure it through here, with the same flags, so
# neither invalidates the other's objects.
set -euo pipefail
cd "$(dirname "$0")/.."
dir=${DDPD_ASAN_DIR:-build-asan}
if ! command -v clang++ >/dev/null; then
  echo "build_instrumented.sh: clang++ not found (scripts/setup.sh installs clang and libclang-rt-14-dev)" >&2
  exit 1
fi
cmake -S . -B "$dir" -DCMAKE_CXX_COMPILER=clang++ -DDDPD_FUZZ=ON -DCMAKE_BUILD_TYPE=Sanitize \
  "-DCMAKE_CXX_FLAGS_SANITIZE=-O1 -gline-tables-only -DNDEBUG" "-DDDPD_TEST_COMPILE_OPTIONS=-O0;-fno-sanitize=undefined,fuzzer-no-link" >/dev/null
if (($#)); then
  cmake --build "$dir" -j "$(nproc)" --target "$@"
else
  cmake --build "$dir" -j "$(nproc)"
fi
