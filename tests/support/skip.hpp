// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// A case that cannot run on this machine (an allocator, a tool or a limit it lacks) says so and
// returns. The marker makes CTest count the case as skipped (tests/CMakeLists.txt sets it as the
// skip pattern of every test), so a skip never reads as a pass.

#include <catch2/catch.hpp>

#define DDPD_SKIP(reason)          \
  do {                             \
    WARN("DDPD_SKIP: " << reason); \
    return;                        \
  } while (false)
