// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/solver/stationarity.hpp"

#include <algorithm>
#include <cmath>
#include <complex>

#include "ddpd/solver/workspace_size.hpp"

namespace ddpd {

FinalChecks::FinalChecks(const Problem& problem)
    : problem_(problem),
      costs_(problem),
      adjoint_(problem.state_dim(), problem.horizon + 1),
      gradient_(problem.control_dim(), problem.horizon),
      step_(problem.state_dim(), problem.state_dim()),
      eigen_(problem.state_dim()) {
  cost_.Resize(problem.state_dim(), problem.control_dim(), problem.num_delays() + 1);
  // Only gradients are read here, but a coupled cost writes its cross blocks too.
  cost_.FitCoupling(problem.state_dim(), problem.control_dim(), problem.stage_cost->coupling());
  cost_.FitCoupling(problem.state_dim(), problem.control_dim(), problem.terminal_cost->coupling());
}

WorkspaceSize FinalChecksWorkspace(const SolverDimensions& d) {
  const double n = d.n;
  return WorkspaceSize{d.n * (d.horizon + 1) + d.m * d.horizon + 4 * n * n + 6 * n, 0, 12} +
         CostDerivativesWorkspace(d);
}

const Matrix& FinalChecks::Gradient(const Trajectory& traj, const std::vector<Matrix>& jacobians) {
  const int n = problem_.state_dim(), m = problem_.control_dim(), k = problem_.num_delays();
  const int horizon = problem_.horizon;
  const std::vector<int>& active = problem_.dynamics->active_blocks();
  adjoint_.setZero();
  problem_.terminal_cost->Derivatives(traj.window(horizon), Vector(), cost_, costs_.terminal.get());
  for (int j = 0; j <= k && horizon - j >= 1; ++j)
    adjoint_.col(horizon - j) += cost_.state_gradient.col(j);
  for (int i = horizon - 1; i >= 0; --i) {
    // p_{i+1} is complete: every window that holds x_{i+1} (i+1 .. i+1+k) is done.
    const Matrix& jac = jacobians[i];
    problem_.stage_cost->Derivatives(traj.window(i), traj.controls.col(i), cost_,
                                     costs_.stage.get());
    const auto p_next = adjoint_.col(i + 1);
    gradient_.col(i) = cost_.control_gradient;
    gradient_.col(i).noalias() += jac.rightCols(m).transpose().lazyProduct(p_next);
    for (int j = 0; j <= k && i - j >= 1; ++j) adjoint_.col(i - j) += cost_.state_gradient.col(j);
    for (size_t a = 0; a < active.size(); ++a) {
      const int t = i - active[a];
      if (t < 1) continue;  // the history cannot move
      adjoint_.col(t).noalias() += jac.middleCols(a * n, n).transpose().lazyProduct(p_next);
    }
  }
  return gradient_;
}

double FinalChecks::Stationarity(const Trajectory& traj) const {
  const ControlBounds& bounds = problem_.control_bounds;
  const bool box = bounds.active();
  double worst = 0;
  for (Eigen::Index i = 0; i < gradient_.cols(); ++i)
    for (Eigen::Index c = 0; c < gradient_.rows(); ++c) {
      double g = gradient_(c, i);
      const double u = traj.controls(c, i);
      if (box && u == bounds.lower[c] && u == bounds.upper[c])
        g = 0;
      else if (box && u == bounds.lower[c])
        g = std::min(g, 0.0);  // only an increase is allowed: g > 0 pushes outwards
      else if (box && u == bounds.upper[c])
        g = std::max(g, 0.0);
      worst = std::max(worst, std::abs(g));
    }
  return worst / (1.0 + std::abs(traj.cost));
}

void FinalChecks::CheckEulerSteps(const std::vector<Matrix>& jacobians,
                                  SolveDiagnostics& diagnostics) {
  diagnostics.unstable_steps = 0;
  diagnostics.first_unstable_step = -1;
  diagnostics.worst_step_growth = 0;
  diagnostics.worst_step_factor = 0;
  const int n = problem_.state_dim();
  const std::vector<int>& active = problem_.dynamics->active_blocks();
  if (!(problem_.dynamics->explicit_euler_step() > 0) || active.empty() || active[0] != 0) return;
  for (int i = 0; i < problem_.horizon; ++i) {
    // |1 + z| <= ||f_0||_inf for every eigenvalue: no eigen solve where that rules it out.
    const auto f_0 = jacobians[i].leftCols(n);
    if (f_0.cwiseAbs().rowwise().sum().maxCoeff() <= SolveDiagnostics::kUnstableStepGrowth)
      continue;
    step_ = f_0;
    step_.diagonal().array() -= 1.0;  // dt F_x
    eigen_.compute(step_, false);
    if (eigen_.info() != Eigen::Success) continue;
    bool unstable = false;
    for (Eigen::Index e = 0; e < n; ++e) {
      const std::complex<double> z = eigen_.eigenvalues()[e];
      const double growth = std::abs(1.0 + z) / std::max(1.0, std::exp(z.real()));
      if (growth <= SolveDiagnostics::kUnstableStepGrowth) continue;
      unstable = true;
      if (growth > diagnostics.worst_step_growth) {
        diagnostics.worst_step_growth = growth;
        diagnostics.worst_step_factor = std::abs(z);
      }
    }
    if (unstable) {
      if (diagnostics.unstable_steps == 0) diagnostics.first_unstable_step = i;
      ++diagnostics.unstable_steps;
    }
  }
}

}  // namespace ddpd
