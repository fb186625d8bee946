// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/models/pendulum_dynamics.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "ddpd/models/rk4_step.hpp"

namespace ddpd {
namespace {

using Jacobian23 = Eigen::Matrix<double, 2, 3>;

// A 2-vector quantity of the RK4 step with its derivatives in z = (theta, theta_dot, u).
struct Tracked {
  Eigen::Vector2d value;
  Jacobian23 first;                       // d value / dz
  std::array<Eigen::Matrix3d, 2> second;  // d2 value[r] / dz2 (only when tracking second order)
};

// K = F(X, u) with derivatives, F = (X_1, -a sin X_0 - b X_1 + u). The control enters F
// linearly with coefficient 1, so its own derivative is the unit row e_u and it adds nothing
// to the second derivatives beyond what X carries.
void Rhs(double a, double b, const Tracked& X, double u, bool second, Tracked& K) {
  const double sin0 = std::sin(X.value[0]), cos0 = std::cos(X.value[0]);
  K.value[0] = X.value[1];
  K.value[1] = -a * sin0 - b * X.value[1] + u;
  K.first.row(0) = X.first.row(1);
  K.first.row(1) = -a * cos0 * X.first.row(0) - b * X.first.row(1);
  K.first(1, 2) += 1.0;  // e_u
  if (second) {
    // The outer product is formed on its own (entries dX_i dX_j, commutative) so that the
    // result stays exactly symmetric; folding the scalar into one factor would not.
    const Eigen::Matrix3d outer = X.first.row(0).transpose() * X.first.row(0);
    K.second[0] = X.second[1];
    K.second[1] = -a * cos0 * X.second[0] - b * X.second[1] + (a * sin0) * outer;
  }
}

// The RK4 arithmetic on Tracked (models/rk4_step.hpp): linear combinations, so derivatives
// combine as the values do.
struct TrackedRk4Arithmetic {
  bool second;
  Tracked Stage(const Tracked& base, double c, const Tracked& K) const {
    Tracked out;
    out.value = base.value + c * K.value;
    out.first = base.first + c * K.first;
    if (second)
      for (int r = 0; r < 2; ++r) out.second[r] = base.second[r] + c * K.second[r];
    return out;
  }
  void Advance(Tracked& x, double w, const Tracked& k1, const Tracked& k2, const Tracked& k3,
               const Tracked& k4) const {
    x.value += w * (k1.value + 2.0 * k2.value + 2.0 * k3.value + k4.value);
    x.first += w * (k1.first + 2.0 * k2.first + 2.0 * k3.first + k4.first);
    if (second)
      for (int r = 0; r < 2; ++r)
        x.second[r] += w * (k1.second[r] + 2.0 * k2.second[r] + 2.0 * k3.second[r] + k4.second[r]);
  }
};

}  // namespace

std::string ValidatePendulumParameters(const PendulumParameters& p) {
  std::ostringstream why;
  auto positive = [&](double v, const char* name) {
    if (!(v > 0) || !std::isfinite(v)) why << name << " must be a finite number > 0; ";
  };
  positive(p.mass, "mass");
  positive(p.length, "length");
  positive(p.dt, "dt");
  if (!(p.observation_scale > 0 && p.observation_scale < 1))
    why << "observation_scale must be in (0, 1); ";
  if (!(p.damping >= 0) || !std::isfinite(p.damping))
    why << "damping must be a finite number >= 0; ";
  if (!(p.gravity >= 0) || !std::isfinite(p.gravity))
    why << "gravity must be a finite number >= 0; ";
  if (p.substeps < 1) why << "substeps must be >= 1; ";
  return why.str();
}

Eigen::Vector2d PendulumStepDerivatives(const PendulumParameters& p, const Eigen::Vector2d& x,
                                        double u, Jacobian23& jacobian,
                                        std::array<Eigen::Matrix3d, 2>* hessians) {
  const bool second = hessians != nullptr;
  // Same coefficients and operation order as PendulumRhs / PendulumStep.
  const double a = p.gravity / p.length, b = p.damping / (p.mass * p.length * p.length);
  Tracked start;
  start.value = x;
  start.first << 1, 0, 0, 0, 1, 0;  // d x / dz = [I 0]
  start.second[0].setZero();
  start.second[1].setZero();
  const Tracked state = Rk4Step(
      start, p.dt, p.substeps,
      [&](const Tracked& X) {
        Tracked K;
        Rhs(a, b, X, u, second, K);
        return K;
      },
      TrackedRk4Arithmetic{second});
  jacobian = state.first;
  if (second) *hessians = state.second;
  return state.value;
}

PendulumDynamics::PendulumDynamics(const PendulumParameters& parameters) : parameters_(parameters) {
  const std::string why = ValidatePendulumParameters(parameters_);
  if (!why.empty()) throw std::invalid_argument("PendulumDynamics: " + why);
}

void PendulumDynamics::Next(const WindowView& w, ConstVectorRef u, VectorRef next,
                            ModelScratch*) const {
  // A fixed-size target: g++ 12 otherwise emits the 8-wide AVX-512 copy path that a 2-vector
  // never takes, and -Warray-bounds reports it.
  next.head<2>() = PendulumStep(parameters_, w.block(0), u[0]);
}

void PendulumDynamics::Jacobian(const WindowView& w, ConstVectorRef u, MatrixRef jacobian,
                                ModelScratch*) const {
  Jacobian23 first;
  PendulumStepDerivatives(parameters_, w.block(0), u[0], first, nullptr);
  jacobian.topLeftCorner<2, 3>() = first;  // fixed-size, as in Next
}

void PendulumDynamics::HessianContraction(const WindowView& w, ConstVectorRef u,
                                          ConstVectorRef lambda, MatrixRef hessian,
                                          ModelScratch*) const {
  Jacobian23 first;
  std::array<Eigen::Matrix3d, 2> second;
  PendulumStepDerivatives(parameters_, w.block(0), u[0], first, &second);
  // Each second[r] is symmetric entry for entry (built from symmetric terms only), so the
  // contraction is exactly symmetric too.
  hessian = lambda[0] * second[0] + lambda[1] * second[1];
}

}  // namespace ddpd
