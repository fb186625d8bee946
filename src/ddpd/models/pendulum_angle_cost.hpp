// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Pendulum swing-up cost on the current state (window block 0 only):
//   stage     L   = angle_weight (1 - cos(theta - target)) + 1/2 control_weight |u|^2
//   terminal  L_N = angle_weight (1 - cos(theta - target))      (constructed with the terminal
//                                                               weight as angle_weight; u empty)
// 1 - cos(theta - target) is smooth in theta and 2 pi periodic, so there is no branch cut where
// the swing passes (an atan2 error would jump by 2 pi at the bottom or the top).
//
// The angle comes from one of two places (chosen at construction):
//  - kVisible: the network's visible coordinates v = (x[0], x[1]) = scale (sin theta, -cos theta)
//    (any scale > 0): sin theta = v1 / |v|, cos theta = -v2 / |v|, so
//      1 - cos(theta - target) = 1 - (a . v) / |v|,   a = (sin target, -cos target).
//    The angle is undefined at |v| = 0. |v| is replaced by r = sqrt(|v|^2 + eps^2), eps = 1e-6:
//    everything stays finite and smooth there (at v = 0 the cost is angle_weight, its gradient
//    angle_weight a / eps and its Hessian zero), and for the |v| ~ scale ~ 1 the network
//    produces the relative change is eps^2 / (2 |v|^2) ~ 1e-12, far below anything measured.
//    States beyond the first two (hidden units) do not enter: their derivatives are zero.
//  - kState: theta = x[0] directly (the true pendulum's state (theta, theta_dot)); the other
//    states have zero derivatives.
// Evaluation allocates nothing.

#include "ddpd/core/enum_names.hpp"
#include "ddpd/model/window_cost.hpp"

namespace ddpd {

enum class AngleSource { kVisible, kState };
inline constexpr EnumName<AngleSource> kAngleSourceNames[] = {{AngleSource::kVisible, "visible"},
                                                              {AngleSource::kState, "state"}};

class PendulumAngleCost final : public WindowCost {
 public:
  // state_dim: n of the model (>= 2 for kVisible, >= 1 for kState). Weights must be finite and
  // >= 0, target_angle finite (radians, theta = 0 hanging, pi upright). Throws
  // std::invalid_argument otherwise. control_weight is unused for a terminal cost (u empty).
  PendulumAngleCost(AngleSource source, double angle_weight, double control_weight,
                    double target_angle, int state_dim);

  // w: k+1 blocks of n (only block 0 is read); u: m entries, or empty for a terminal cost.
  double Value(const WindowView& w, ConstVectorRef u, CostScratch* scratch) const override;
  // out sized by CostDerivatives::Resize(n, m, k+1): writes the whole state gradient (zero
  // beyond block 0 and beyond the angle coordinates), block 0 of the state Hessian, a zero
  // cross Hessian, and the control terms when u is not empty.
  void Derivatives(const WindowView& w, ConstVectorRef u, CostDerivatives& out,
                   CostScratch* scratch) const override;
  bool HasStateHessianBlock(int j) const override { return j == 0; }

  // eps of the |v| regularisation (kVisible).
  static constexpr double kRadiusRegularization = 1e-6;

  AngleSource source() const { return source_; }

 private:
  AngleSource source_;
  double angle_weight_, control_weight_, target_angle_;
  double target_sin_, target_cos_;  // of target_angle
};

}  // namespace ddpd
