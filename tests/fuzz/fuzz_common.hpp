// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Shared by the libFuzzer targets (tests/fuzz/fuzz_*.cpp, built with -DDDPD_FUZZ=ON).
//
// What counts as a finding: a clean input error is the loaders' documented answer to a bad
// file (a ConfigError, which the CLI reports with exit code 2), so it is fine. Anything else
// escaping a loader (std::bad_alloc, std::invalid_argument, an nlohmann or yaml-cpp exception,
// ...) would reach main() as an internal error (exit 1) or terminate the process, so it is
// reported here and the process aborts, which libFuzzer records as a crash with the input.
// Crashes, sanitizer reports, timeouts (-timeout) and memory over -rss_limit_mb /
// -malloc_limit_mb are reported by libFuzzer itself.

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "ddpd/config/config_error.hpp"

namespace ddpd::fuzz {

[[noreturn]] inline void Finding(const std::string& what) {
  std::fprintf(stderr, "FUZZ FINDING: %s\n", what.c_str());
  std::abort();
}

// Runs body; true if it returned, false if it threw a ConfigError. Any other exception is a
// finding.
template <typename Body>
bool CleanErrorOr(Body&& body) {
  try {
    body();
    return true;
  } catch (const io::ConfigError&) {
    return false;
  } catch (const std::exception& e) {
    Finding(std::string("unexpected exception (not a ConfigError): ") + e.what());
  } catch (...) {
    Finding("unexpected exception of a non-std type");
  }
}

// Aborts with message when a property the loaders promise does not hold.
inline void Check(bool ok, const std::string& message) {
  if (!ok) Finding(message);
}

}  // namespace ddpd::fuzz
