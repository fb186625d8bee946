// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// How far a pole angle is from upright, for the plants with a pole (pendulum, cart-pole): the
// angle is 0 hanging and pi upright; the result is |angle - pi| wrapped into [0, 180] degrees.

#include <cmath>

namespace ddpd {

inline double UprightAngleErrorDegrees(double angle) {
  constexpr double kPi = 3.141592653589793;
  return std::abs(std::remainder(angle - kPi, 2 * kPi)) * 180.0 / kPi;
}

}  // namespace ddpd
