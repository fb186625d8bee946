// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/models/pendulum_angle_cost.hpp"

#include <cmath>
#include <stdexcept>

namespace ddpd {
namespace {

bool NonNegative(double v) { return std::isfinite(v) && v >= 0; }

}  // namespace

PendulumAngleCost::PendulumAngleCost(AngleSource source, double angle_weight, double control_weight,
                                     double target_angle, int state_dim)
    : source_(source),
      angle_weight_(angle_weight),
      control_weight_(control_weight),
      target_angle_(target_angle),
      target_sin_(std::sin(target_angle)),
      target_cos_(std::cos(target_angle)) {
  if (!NonNegative(angle_weight) || !NonNegative(control_weight) || !std::isfinite(target_angle))
    throw std::invalid_argument(
        "PendulumAngleCost: weights must be finite and >= 0, the target angle finite");
  if (state_dim < (source == AngleSource::kVisible ? 2 : 1))
    throw std::invalid_argument(
        "PendulumAngleCost: the angle from the visible states needs n >= 2, from the state n >= 1");
}

double PendulumAngleCost::Value(const WindowView& w, ConstVectorRef u, CostScratch*) const {
  const auto x = w.block(0);
  double angle_error;  // 1 - cos(theta - target)
  if (source_ == AngleSource::kVisible) {
    // a . v with a = (sin target, -cos target): |v| cos(theta - target).
    const double along = target_sin_ * x[0] - target_cos_ * x[1];
    const double radius =
        std::sqrt(x[0] * x[0] + x[1] * x[1] + kRadiusRegularization * kRadiusRegularization);
    angle_error = 1.0 - along / radius;
  } else {
    angle_error = 1.0 - std::cos(x[0] - target_angle_);
  }
  double value = angle_weight_ * angle_error;
  if (u.size() > 0) value += 0.5 * control_weight_ * u.squaredNorm();
  return value;
}

void PendulumAngleCost::Derivatives(const WindowView& w, ConstVectorRef u, CostDerivatives& out,
                                    CostScratch*) const {
  const int n = w.state_dim();
  const auto x = w.block(0);
  out.state_gradient.setZero();
  auto hessian = out.state_hessian.leftCols(n);  // block 0, the only one the solver reads
  hessian.setZero();
  if (source_ == AngleSource::kVisible) {
    // L = W (1 - g), g = (a . v) / r, r = sqrt(|v|^2 + eps^2), so dr/dv = v / r and
    //   grad g = a / r - (a . v) v / r^3
    //   hess g = -(a v^T + v a^T) / r^3 - (a . v) I / r^3 + 3 (a . v) v v^T / r^5.
    const double a0 = target_sin_, a1 = -target_cos_;
    const double v0 = x[0], v1 = x[1];
    const double r2 = v0 * v0 + v1 * v1 + kRadiusRegularization * kRadiusRegularization;
    const double r = std::sqrt(r2), r3 = r2 * r, r5 = r3 * r2;
    const double along = a0 * v0 + a1 * v1;
    const double W = angle_weight_;
    out.state_gradient(0, 0) = -W * (a0 / r - along * v0 / r3);
    out.state_gradient(1, 0) = -W * (a1 / r - along * v1 / r3);
    hessian(0, 0) = -W * (-2.0 * a0 * v0 / r3 - along / r3 + 3.0 * along * v0 * v0 / r5);
    hessian(1, 1) = -W * (-2.0 * a1 * v1 / r3 - along / r3 + 3.0 * along * v1 * v1 / r5);
    hessian(0, 1) = hessian(1, 0) = -W * (-(a0 * v1 + a1 * v0) / r3 + 3.0 * along * v0 * v1 / r5);
  } else {
    const double error = x[0] - target_angle_;
    out.state_gradient(0, 0) = angle_weight_ * std::sin(error);
    hessian(0, 0) = angle_weight_ * std::cos(error);
  }
  out.cross_hessian.setZero();  // the angle and the control cost are separate
  if (u.size() > 0) {
    out.control_gradient = control_weight_ * u;
    out.control_hessian.setZero();
    out.control_hessian.diagonal().setConstant(control_weight_);
  }
}

}  // namespace ddpd
