// SPDX-License-Identifier: BSD-3-Clause
// Embedding ddpd's solver in a C++ program: a delayed model and a cost written here, solved by
// Delayed DDP, J and the first feedback gains printed. Builds against the installed package:
//   find_package(ddpd REQUIRED)  target_link_libraries(app PRIVATE ddpd::core)
//
// The plant: a cart on a spring whose damper acts on the velocity it had `delay_steps` steps
// ago (a delayed damper), with a cubic stiffening, driven by a force u:
//   p' = v,   v' = -p - 0.1 p^3 - c v(t - tau) + u,
// discretised by explicit Euler with step dt: x_{i+1} = f(x_i, x_{i-k}, u_i).
// The cost steers the cart from p = 1 to rest at 0: L = q |x_i|^2 + r u_i^2, L_N = 10 q |x_N|^2.

#include <cstdio>
#include <memory>
#include <vector>

#include "ddpd/ddpd.hpp"

namespace {

constexpr int kStates = 2;    // p, v
constexpr int kControls = 1;  // u

class DelayedDamperCart final : public ddpd::DelayedDynamics {
 public:
  DelayedDamperCart(double dt, int delay_steps, double damping)
      : dt_(dt), delay_steps_(delay_steps), damping_(damping), active_{0, delay_steps} {}

  int state_dim() const override { return kStates; }
  int control_dim() const override { return kControls; }
  int num_delays() const override { return delay_steps_; }
  // f reads the current state (block 0) and the delayed one (block k): the solver skips the rest.
  const std::vector<int>& active_blocks() const override { return active_; }

  void Next(const ddpd::WindowView& w, ddpd::ConstVectorRef u, ddpd::VectorRef next,
            ddpd::ModelScratch*) const override {
    const auto x = w.block(0);
    const auto delayed = w.block(delay_steps_);
    next[0] = x[0] + dt_ * x[1];
    next[1] = x[1] + dt_ * (-x[0] - 0.1 * x[0] * x[0] * x[0] - damping_ * delayed[1] + u[0]);
  }

  // Columns: [df/dx_i (2), df/dx_{i-k} (2), df/du (1)].
  void Jacobian(const ddpd::WindowView& w, ddpd::ConstVectorRef, ddpd::MatrixRef jacobian,
                ddpd::ModelScratch*) const override {
    const double p = w.block(0)[0];
    jacobian.setZero();
    jacobian(0, 0) = 1.0;
    jacobian(0, 1) = dt_;
    jacobian(1, 0) = dt_ * (-1.0 - 0.3 * p * p);
    jacobian(1, 1) = 1.0;
    jacobian(1, 3) = -dt_ * damping_;
    jacobian(1, 4) = dt_;
  }

  // lambda . f_zz: only the cubic term of v' is curved (d2/dp2 of -0.1 p^3 = -0.6 p).
  void HessianContraction(const ddpd::WindowView& w, ddpd::ConstVectorRef,
                          ddpd::ConstVectorRef lambda, ddpd::MatrixRef hessian,
                          ddpd::ModelScratch*) const override {
    hessian.setZero();
    hessian(0, 0) = lambda[1] * dt_ * (-0.6 * w.block(0)[0]);
  }

 private:
  double dt_;
  int delay_steps_;
  double damping_;
  std::vector<int> active_;
};

// q |x_i|^2 + r |u_i|^2 on the newest state of the window (a terminal cost gets an empty u).
class QuadraticCost final : public ddpd::WindowCost {
 public:
  QuadraticCost(double q, double r) : q_(q), r_(r) {}

  // No work memory needed, so no CreateScratch(): the scratch pointer is always null here.
  double Value(const ddpd::WindowView& w, ddpd::ConstVectorRef u,
               ddpd::CostScratch*) const override {
    return q_ * w.block(0).squaredNorm() + r_ * u.squaredNorm();
  }
  void Derivatives(const ddpd::WindowView& w, ddpd::ConstVectorRef u, ddpd::CostDerivatives& out,
                   ddpd::CostScratch*) const override {
    const int n = w.state_dim();
    out.state_gradient.setZero();
    out.state_gradient.col(0) = 2.0 * q_ * w.block(0);
    out.state_hessian.setZero();
    out.state_hessian.leftCols(n).diagonal().setConstant(2.0 * q_);
    out.cross_hessian.setZero();
    out.control_gradient = 2.0 * r_ * u;
    out.control_hessian.setIdentity();
    out.control_hessian *= 2.0 * r_;
  }
  bool HasStateHessianBlock(int j) const override { return j == 0; }

 private:
  double q_, r_;
};

}  // namespace

int main() {
  const double dt = 0.05;
  const int delay_steps = 8;  // tau = 0.4 s
  ddpd::Problem problem;
  problem.dynamics = std::make_shared<DelayedDamperCart>(dt, delay_steps, 0.8);
  problem.stage_cost = std::make_shared<QuadraticCost>(1.0, 0.1);
  problem.terminal_cost = std::make_shared<QuadraticCost>(10.0, 0.0);
  problem.horizon = 120;
  problem.time_step = dt;
  // The history x_0, x_{-1}, ..., x_{-k} (column j = x_{-j}): at rest at p = 1.
  problem.initial_history = ddpd::Matrix::Zero(kStates, delay_steps + 1);
  problem.initial_history.row(0).setOnes();
  if (const std::string why = problem.Validate(); !why.empty()) {
    std::fprintf(stderr, "problem: %s\n", why.c_str());
    return 2;
  }

  ddpd::SolverOptions options;  // full second-order Delayed DDP, the defaults of `ddpd solve`
  options.max_iterations = 100;
  ddpd::Solver solver(problem, options);
  const ddpd::Matrix initial_controls = ddpd::Matrix::Zero(kControls, problem.horizon);
  const ddpd::SolveSummary summary = solver.Solve(initial_controls);

  std::printf("ddpd %s: %s after %d iterations\n", ddpd::kVersionString, summary.Message().c_str(),
              summary.iterations);
  std::printf("J = %.10g (initial %.10g)\n", summary.final_cost, summary.initial_cost);
  // The feedback law u_i = u_bar_i + d_i + sum_j K_i^j (x_{i-j} - x_bar_{i-j}): gains[i] is
  // m x n(k+1), its column block j multiplying x_{i-j}; here only j = 0 and j = k are nonzero.
  const ddpd::Matrix& gains = solver.policy().gains[0];
  for (const int j : {0, delay_steps}) {
    const ddpd::Matrix block = gains.block(0, j * kStates, kControls, kStates);
    std::printf("K_0 on x_{-%d}: [%.6f, %.6f]\n", j, block(0, 0), block(0, 1));
  }
  return summary.status == ddpd::SolverStatus::kConverged ? 0 : 1;
}
