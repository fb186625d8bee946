// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The true pendulum (models/pendulum.hpp) as DelayedDynamics without delay: k = 0, state
// x = (theta, theta_dot) (n = 2), control u (m = 1, an angular acceleration), one step of dt =
// PendulumStep (p.substeps classical RK4 steps). The stacked variable is z = (theta, theta_dot, u).
//
// Derivatives are those of the discrete RK4 map itself (not of the continuous flow), so they are
// exact for the f the solver rolls out: every RK4 stage is propagated together with its first
// and second derivatives in z (forward-mode, second order). For a stage
//   X = x + c h K_prev,   K = F(X, u),   F = (X_1, -a sin X_0 - b X_1 + u)
//   (a = g / l, b = c / (m l^2)):
//   dK_0 = dX_1,                       dK_1 = -a cos X_0 dX_0 - b dX_1 + e_u
//   d2K_0 = d2X_1,                     d2K_1 = -a cos X_0 d2X_0 - b d2X_1 + a sin X_0 dX_0 dX_0^T
// where dX (1 x 3) and d2X (3 x 3) are the derivatives of X in z, and e_u = dz u = (0, 0, 1); the
// combination x + h/6 (K_1 + 2 K_2 + 2 K_3 + K_4) is linear, so its derivatives combine the
// same way. Everything is fixed-size (2 x 3 and 3 x 3), on the stack: no heap allocation, and
// the model needs no scratch.

#include <Eigen/Core>
#include <array>
#include <memory>
#include <string>
#include <vector>

#include "ddpd/model/delayed_dynamics.hpp"
#include "ddpd/models/pendulum.hpp"

namespace ddpd {

// Empty if p describes a pendulum the model can integrate (mass, length, dt > 0; damping,
// gravity >= 0; observation_scale in (0, 1); substeps >= 1; all finite), else what is wrong.
// The one rule set: the config readers (io/model_types/pendulum.hpp) check the same bounds.
std::string ValidatePendulumParameters(const PendulumParameters& p);

// Derivatives of x_next = PendulumStep(p, x, u) in z = (theta, theta_dot, u):
//   jacobian (2 x 3), and if hessians is not null, (*hessians)[r] = d2 x_next[r] / dz2 (3 x 3).
// Returns x_next (the same value as PendulumStep, up to rounding of the same operations).
Eigen::Vector2d PendulumStepDerivatives(const PendulumParameters& p, const Eigen::Vector2d& x,
                                        double u, Eigen::Matrix<double, 2, 3>& jacobian,
                                        std::array<Eigen::Matrix3d, 2>* hessians);

class PendulumDynamics final : public DelayedDynamics {
 public:
  // Throws std::invalid_argument with ValidatePendulumParameters' text for invalid parameters.
  explicit PendulumDynamics(const PendulumParameters& parameters);

  int state_dim() const override { return 2; }
  int control_dim() const override { return 1; }
  int num_delays() const override { return 0; }
  const std::vector<int>& active_blocks() const override { return active_; }

  // next (2) = PendulumStep(p, w.block(0), u[0]); u has 1 entry; scratch is not used.
  void Next(const WindowView& w, ConstVectorRef u, VectorRef next,
            ModelScratch* scratch) const override;
  // jacobian: 2 x 3, columns (theta, theta_dot, u).
  void Jacobian(const WindowView& w, ConstVectorRef u, MatrixRef jacobian,
                ModelScratch* scratch) const override;
  // lambda (2); hessian: 3 x 3 = lambda_0 d2 theta_next / dz2 + lambda_1 d2 theta_dot_next / dz2.
  void HessianContraction(const WindowView& w, ConstVectorRef u, ConstVectorRef lambda,
                          MatrixRef hessian, ModelScratch* scratch) const override;

  const PendulumParameters& parameters() const { return parameters_; }

 private:
  PendulumParameters parameters_;
  std::vector<int> active_{0};
};

}  // namespace ddpd
