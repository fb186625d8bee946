// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/models/cartpole_dynamics.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "ddpd/models/second_order_dual.hpp"

namespace ddpd {

std::string ValidateCartPoleParameters(const CartPoleParameters& p) {
  std::ostringstream why;
  auto positive = [&](double v, const char* name) {
    if (!(v > 0) || !std::isfinite(v)) why << name << " must be a finite number > 0; ";
  };
  auto nonnegative = [&](double v, const char* name) {
    if (!(v >= 0) || !std::isfinite(v)) why << name << " must be a finite number >= 0; ";
  };
  positive(p.cart_mass, "cart_mass");
  positive(p.pole_mass, "pole_mass");
  positive(p.pole_length, "pole_length");
  positive(p.dt, "dt");
  positive(p.position_scale, "position_scale");
  nonnegative(p.gravity, "gravity");
  nonnegative(p.cart_friction, "cart_friction");
  nonnegative(p.pole_friction, "pole_friction");
  if (!(p.observation_scale > 0 && p.observation_scale < 1))
    why << "observation_scale must be in (0, 1); ";
  if (p.substeps < 1) why << "substeps must be >= 1; ";
  return why.str();
}

Eigen::Vector4d CartPoleStepDerivatives(const CartPoleParameters& p, const Eigen::Vector4d& x,
                                        double u, Eigen::Matrix<double, 4, 5>& jacobian,
                                        std::array<Eigen::Matrix<double, 5, 5>, 4>* hessians) {
  using D = Dual2<5>;
  CartPoleState<D> state;
  for (int i = 0; i < 4; ++i) state[i] = D::Variable(x[i], i);
  const CartPoleState<D> next = CartPoleStep(p, state, D::Variable(u, 4));
  Eigen::Vector4d value;
  for (int r = 0; r < 4; ++r) {
    value[r] = next[r].v;
    jacobian.row(r) = next[r].g.transpose();
    // The rules keep H symmetric in exact arithmetic and with separately rounded products, but
    // a compiler may fuse a_i b_j + b_i a_j into one fma, which is not symmetric: averaging with
    // the transpose makes it symmetric entry for entry whatever the compiler did.
    if (hessians) (*hessians)[r] = 0.5 * (next[r].h + next[r].h.transpose());
  }
  return value;
}

CartPoleDynamics::CartPoleDynamics(const CartPoleParameters& parameters) : parameters_(parameters) {
  const std::string why = ValidateCartPoleParameters(parameters_);
  if (!why.empty()) throw std::invalid_argument("CartPoleDynamics: " + why);
}

void CartPoleDynamics::Next(const WindowView& w, ConstVectorRef u, VectorRef next,
                            ModelScratch*) const {
  const auto x = w.block(0);
  const CartPoleState<double> out =
      CartPoleStep(parameters_, CartPoleState<double>{x[0], x[1], x[2], x[3]}, u[0]);
  for (int i = 0; i < 4; ++i) next[i] = out[i];
}

void CartPoleDynamics::Jacobian(const WindowView& w, ConstVectorRef u, MatrixRef jacobian,
                                ModelScratch*) const {
  Eigen::Matrix<double, 4, 5> first;
  CartPoleStepDerivatives(parameters_, w.block(0), u[0], first, nullptr);
  jacobian = first;
}

void CartPoleDynamics::HessianContraction(const WindowView& w, ConstVectorRef u,
                                          ConstVectorRef lambda, MatrixRef hessian,
                                          ModelScratch*) const {
  Eigen::Matrix<double, 4, 5> first;
  std::array<Eigen::Matrix<double, 5, 5>, 4> second;
  CartPoleStepDerivatives(parameters_, w.block(0), u[0], first, &second);
  // Each second[r] is exactly symmetric (models/second_order_dual.hpp), so the sum is too.
  hessian =
      lambda[0] * second[0] + lambda[1] * second[1] + lambda[2] * second[2] + lambda[3] * second[3];
}

}  // namespace ddpd
