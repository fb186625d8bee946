// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// A delay in seconds is usable only as a whole number of time steps k = delay / dt. Configs give
// both as decimals (0.3 / 0.1 = 2.9999999999999996), so "whole" allows a rounding-sized slack;
// the config reader, the RNN's repeated delay and the expressions' delay() all use this one.

#include <cmath>
#include <optional>

namespace ddpd {

// In steps: far above the rounding of a decimal quotient, far below any real fraction of a step.
inline constexpr double kDelayStepTolerance = 1e-9;

// The whole number of steps `steps` (a delay over dt) lies within kDelayStepTolerance of; none
// when there is no such number (NaN and infinity included).
inline std::optional<double> WholeDelaySteps(double steps) {
  const double whole = std::round(steps);
  if (!(std::abs(steps - whole) <= kDelayStepTolerance)) return std::nullopt;
  return whole;
}

}  // namespace ddpd
