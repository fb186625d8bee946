// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The cart-pole (models/cartpole.hpp) as DelayedDynamics without delay: k = 0, state
// (x, theta, x_dot, theta_dot) (n = 4), control the horizontal force (m = 1); z = (x, u), 5
// entries. Derivatives are those of the discrete RK4 map itself: CartPoleStep evaluated on
// Dual2<5> numbers seeded with z (exact up to rounding; no heap allocation, no scratch).

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "ddpd/model/delayed_dynamics.hpp"
#include "ddpd/models/cartpole.hpp"

namespace ddpd {

// Empty if p describes a cart-pole the model can integrate (masses, length, dt,
// position_scale > 0; gravity, frictions >= 0; observation_scale in (0, 1); substeps >= 1;
// all finite), else what is wrong. The config reader (io/model_types/cartpole.cpp) checks the
// same bounds.
std::string ValidateCartPoleParameters(const CartPoleParameters& p);

// Derivatives of x_next = CartPoleStep(p, x, u) in z = (x, u): jacobian (4 x 5) and, if hessians
// is not null, (*hessians)[r] = d2 x_next[r] / dz2 (5 x 5, exactly symmetric). Returns x_next,
// bit-identical to CartPoleStep on doubles.
Eigen::Vector4d CartPoleStepDerivatives(const CartPoleParameters& p, const Eigen::Vector4d& x,
                                        double u, Eigen::Matrix<double, 4, 5>& jacobian,
                                        std::array<Eigen::Matrix<double, 5, 5>, 4>* hessians);

class CartPoleDynamics final : public DelayedDynamics {
 public:
  // Throws std::invalid_argument with ValidateCartPoleParameters' text for invalid parameters.
  explicit CartPoleDynamics(const CartPoleParameters& parameters);

  int state_dim() const override { return 4; }
  int control_dim() const override { return 1; }
  int num_delays() const override { return 0; }
  const std::vector<int>& active_blocks() const override { return active_; }

  void Next(const WindowView& w, ConstVectorRef u, VectorRef next,
            ModelScratch* scratch) const override;
  // jacobian: 4 x 5, columns (x, theta, x_dot, theta_dot, u).
  void Jacobian(const WindowView& w, ConstVectorRef u, MatrixRef jacobian,
                ModelScratch* scratch) const override;
  // hessian: 5 x 5 = sum_r lambda_r d2 x_next[r] / dz2.
  void HessianContraction(const WindowView& w, ConstVectorRef u, ConstVectorRef lambda,
                          MatrixRef hessian, ModelScratch* scratch) const override;

  const CartPoleParameters& parameters() const { return parameters_; }

 private:
  CartPoleParameters parameters_;
  std::vector<int> active_{0};
};

}  // namespace ddpd
