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

// Whether this test program is built with AddressSanitizer (GCC defines __SANITIZE_ADDRESS__,
// clang has __has_feature): cases that measure memory or time skip themselves there.
#if defined(__SANITIZE_ADDRESS__)
#define DDPD_TEST_UNDER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define DDPD_TEST_UNDER_ASAN 1
#endif
#endif
#ifdef DDPD_TEST_UNDER_ASAN
constexpr bool kUnderAddressSanitizer = true;
#else
constexpr bool kUnderAddressSanitizer = false;
#endif
