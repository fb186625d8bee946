// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// A state delay tau that is not a whole number of steps: x(t_i - tau) read between window slots.
// With s = tau / dt = l + theta (l = floor s, 0 < theta < 1) the delayed state lies between
// x_{i-l} (lag l) and x_{i-l-1} (lag l + 1):
//   linear: (1 - theta) x_{i-l} + theta x_{i-l-1};
//   cubic:  the cubic Hermite polynomial between those two with Catmull-Rom slopes
//           (x_{i-l+1} - x_{i-l-1}) / 2 at lag l and (x_{i-l} - x_{i-l-2}) / 2 at lag l + 1;
//           at l = 0 there is no newer state x_{i+1}, so the slope at lag 0 is x_i - x_{i-1}.
// Either way the result is a fixed linear combination sum_j c_j x_{i-j} (the weights depend on
// theta only), which is what makes the derivatives of a model reading it exact and cheap.

#include <vector>

#include "ddpd/core/enum_names.hpp"

namespace ddpd {

enum class DelayInterpolation { kLinear, kCubic };
inline constexpr EnumName<DelayInterpolation> kDelayInterpolationNames[] = {
    {DelayInterpolation::kLinear, "linear"}, {DelayInterpolation::kCubic, "cubic"}};

// The combination sum_j weights[j] x_{i - lags[j]} that stands for x(t_i - tau).
struct DelayStencil {
  std::vector<int> lags;        // strictly ascending
  std::vector<double> weights;  // one per lag; they sum to 1
  int window = 0;               // the oldest lag read: the window k a model needs
};

// The stencil for a delay of `steps` = tau / dt > 0 that is not whole (0 < steps - floor(steps)
// < 1; a whole delay reads one slot and needs no stencil). Throws std::invalid_argument otherwise.
DelayStencil FractionalDelayStencil(double steps, DelayInterpolation interpolation);

// The window k that FractionalDelayStencil(steps, interpolation) needs: floor(steps) + 1
// (linear) or + 2 (cubic).
int FractionalDelayWindow(double steps, DelayInterpolation interpolation);

}  // namespace ddpd
