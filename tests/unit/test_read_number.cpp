// SPDX-License-Identifier: BSD-3-Clause
// ReadFiniteNumber, the rule for numbers in CSV cells and expression literals: a whole text, one
// finite number; a number below the smallest double rounds (1e-999 is 0: it was refused as "not
// finite"), one above the largest is refused.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <string>

#include "ddpd/core/read_number.hpp"

namespace {
bool Read(const std::string& text, double& value) {
  return ddpd::ReadFiniteNumber(text.data(), text.data() + text.size(), value);
}
}  // namespace

TEST_CASE("ReadFiniteNumber: whole finite numbers, underflow rounds, overflow is refused") {
  double v = -1;
  CHECK(Read("0.25", v));
  CHECK(v == 0.25);
  CHECK(Read("-1.5e3", v));
  CHECK(v == -1500);
  CHECK(Read("1e-999", v));
  CHECK(v == 0.0);
  CHECK(Read("-1e-999", v));
  CHECK(v == 0.0);
  CHECK(std::signbit(v));    // -0, the nearest double to a tiny negative number
  CHECK(Read("5e-324", v));  // the smallest subnormal
  CHECK(v == std::numeric_limits<double>::denorm_min());
  CHECK(Read("1.7976931348623157e308", v));
  CHECK(v == std::numeric_limits<double>::max());
  v = 7;
  for (const char* bad : {"", "1e999", "-1e999", "inf", "nan", "1e5x", " 1", "1 ", "abc", "--1"}) {
    INFO("'" << bad << "'");
    CHECK_FALSE(Read(bad, v));
    CHECK(v == 7);  // untouched when refused
  }
}
