// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Reading a whole text as a double, the one rule of every number ddpd reads outside YAML (CSV
// cells, expression literals): the text must be a number and nothing else, finite. A number too
// small for a double rounds to the nearest one (0 or a subnormal), as IEEE arithmetic and the
// YAML reader do: 1e-999 is 0, not "not finite". One too large is refused.

#include <charconv>
#include <cmath>
#include <cstdlib>
#include <string>
#include <system_error>

namespace ddpd {

// True and value set when [begin, end) is exactly one finite number.
inline bool ReadFiniteNumber(const char* begin, const char* end, double& value) {
  if (begin == end) return false;
  double parsed = 0;
  const auto [stop, error] = std::from_chars(begin, end, parsed);
  if (stop != end) return false;
  if (error == std::errc::result_out_of_range) {
    // from_chars leaves the value alone out of range; strtod tells underflow (a tiny finite
    // result) from overflow (infinity).
    const std::string text(begin, end);
    parsed = std::strtod(text.c_str(), nullptr);
  } else if (error != std::errc()) {
    return false;
  }
  if (!std::isfinite(parsed)) return false;
  value = parsed;
  return true;
}

}  // namespace ddpd
