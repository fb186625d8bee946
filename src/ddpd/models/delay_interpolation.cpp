// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/models/delay_interpolation.hpp"

#include <cmath>
#include <stdexcept>

namespace ddpd {
namespace {

void Check(double steps) {
  const double fraction = steps - std::floor(steps);
  if (!std::isfinite(steps) || !(steps > 0) || !(fraction > 0))
    throw std::invalid_argument(
        "FractionalDelayStencil: need a finite delay > 0 of a fractional "
        "number of steps");
}

}  // namespace

int FractionalDelayWindow(double steps, DelayInterpolation interpolation) {
  Check(steps);
  const int whole = static_cast<int>(std::floor(steps));
  return whole + (interpolation == DelayInterpolation::kCubic ? 2 : 1);
}

DelayStencil FractionalDelayStencil(double steps, DelayInterpolation interpolation) {
  Check(steps);
  const int l = static_cast<int>(std::floor(steps));
  const double theta = steps - l;
  DelayStencil s;
  s.window = FractionalDelayWindow(steps, interpolation);
  if (interpolation == DelayInterpolation::kLinear) {
    s.lags = {l, l + 1};
    s.weights = {1 - theta, theta};
    return s;
  }
  // Hermite basis in theta, which runs from lag l (theta = 0) to lag l + 1 (theta = 1), i.e.
  // backwards in time: the tangents in theta are minus the time slopes, T = -m dt.
  const double t2 = theta * theta, t3 = t2 * theta;
  const double h00 = 2 * t3 - 3 * t2 + 1, h10 = t3 - 2 * t2 + theta;
  const double h01 = -2 * t3 + 3 * t2, h11 = t3 - t2;
  // T1 = (x_{l+2} - x_l) / 2 in both cases (the older end always has a neighbour in the window).
  if (l == 0) {
    // T0 = x_1 - x_0: one-sided, there is no x_{i+1}.
    s.lags = {0, 1, 2};
    s.weights = {h00 - h10 - h11 / 2, h01 + h10, h11 / 2};
  } else {
    // T0 = (x_{l+1} - x_{l-1}) / 2.
    s.lags = {l - 1, l, l + 1, l + 2};
    s.weights = {-h10 / 2, h00 - h11 / 2, h01 + h10 / 2, h11 / 2};
  }
  return s;
}

}  // namespace ddpd
