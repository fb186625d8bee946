// SPDX-License-Identifier: BSD-3-Clause
// The rule that turns a delay in seconds into k steps (core/delay_steps.hpp), shared by the
// config reader, the RNN model type and the expressions' delay().

#include <catch2/catch.hpp>
#include <cmath>
#include <limits>

#include "ddpd/core/delay_steps.hpp"

namespace ddpd {
namespace test {
namespace {

TEST_CASE("delay steps: decimal quotients that are whole up to rounding give their k",
          "[delay_steps]") {
  CHECK(0.3 / 0.1 != 3.0);  // the rounding the tolerance exists for
  CHECK(WholeDelaySteps(0.3 / 0.1) == 3.0);
  CHECK(WholeDelaySteps(0.0) == 0.0);
  CHECK(WholeDelaySteps(1.0 / 0.02) == 50.0);
  CHECK(WholeDelaySteps(0.1 / 1e-8) == 1e7);
}

TEST_CASE("delay steps: the tolerance is 1e-9 steps, on both sides", "[delay_steps]") {
  CHECK(kDelayStepTolerance == 1e-9);
  CHECK(WholeDelaySteps(2 + 0.9e-9) == 2.0);
  CHECK(WholeDelaySteps(2 - 0.9e-9) == 2.0);
  CHECK_FALSE(WholeDelaySteps(2 + 1.1e-9));
  CHECK_FALSE(WholeDelaySteps(2 - 1.1e-9));
  CHECK_FALSE(WholeDelaySteps(0.33 / 0.1));
  CHECK_FALSE(WholeDelaySteps(2.5));
}

TEST_CASE("delay steps: NaN and infinity are no number of steps", "[delay_steps]") {
  CHECK_FALSE(WholeDelaySteps(std::numeric_limits<double>::quiet_NaN()));
  CHECK_FALSE(WholeDelaySteps(std::numeric_limits<double>::infinity()));
  CHECK_FALSE(WholeDelaySteps(-std::numeric_limits<double>::infinity()));
}

}  // namespace
}  // namespace test
}  // namespace ddpd
