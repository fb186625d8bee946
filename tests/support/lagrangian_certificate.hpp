// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// A first-order (KKT) certificate of a constrained solve, independent of the solver: at the
// returned trajectory and with the reported multipliers, the gradient of the Lagrangian
//   Lag(u) = J(u) + sum_{i,c} lambda_ic g_c(step i),   g = sign * (value of the WindowCost),
// in every control, by an adjoint pass of its own on the dense augmented state
//   Z_i = (x_i, x_{i-1}, ..., x_{i-k}) in R^{n(k+1)},   Z_{i+1} = F(Z_i, u_i) = (f(Z_i, u_i),
//   x_i, ..., x_{i-k+1}),
// with a_N = d ell_N / dZ, a_i = d ell_i / dZ + F_Z(i)^T a_{i+1}, dLag/du_i = d ell_i / du +
// F_u(i)^T a_{i+1}, ell_i the stage cost plus the multiplied constraints imposed at step i.
// F_Z is formed densely (f's Jacobian scattered into its active blocks, the shift below it), so
// neither the window recursion of the solver's stationarity check nor its buffers are shared.
// The constraint values are recomputed from the functions (not read from the table), J from
// the costs, and the states are checked against the dynamics. Tests only: allocates freely.

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "ddpd/model/problem.hpp"
#include "ddpd/solver/constraint_table.hpp"
#include "ddpd/solver/trajectory.hpp"

namespace ddpd::test {

struct LagrangianCertificate {
  double cost = 0;  // J recomputed from the costs along the states
  // max_{i,c} |P(dLag/du)_{ic}| / (1 + |J|), P the projection by the control box (a control at
  // a bound whose derivative pushes outwards counts 0), and where it is.
  double stationarity = 0;
  int worst_step = -1, worst_control = -1;
  Matrix gradient;  // m x N: dLag/du, unprojected
  // Hard inequalities: active where g >= -tolerance, inactive below.
  double min_active_multiplier = std::numeric_limits<double>::infinity();  // +inf: none active
  double max_inactive_multiplier = 0;                                      // max |lambda|
  int active = 0, inactive = 0;
  // The largest violation of a hard constraint: max(g, 0) of an inequality, |g| of an equality.
  double max_violation = 0;
  int worst_constraint = -1, worst_constraint_step = -1;
  // Consistency of what was handed in: max |table.value - g| where imposed, max |multiplier|
  // where not imposed, and max |x_{i+1} - f(w_i, u_i)| (the states are those of the controls).
  double value_mismatch = 0, unimposed_multiplier = 0, dynamics_defect = 0;
  // Soft constraints: max |lambda - 2 w max(g, 0)| of l2 ones (their multiplier is the
  // penalty's slope), and how far l1 ones leave [0, w] (0: inside).
  double soft_l2_mismatch = 0, soft_l1_excess = 0;
};

namespace certificate_detail {

inline WindowView WindowAt(const Problem& problem, const Matrix& states, int i) {
  const int n = problem.state_dim(), k = problem.num_delays();
  return WindowView(states.data() + static_cast<Eigen::Index>(i + k) * n, n, k,
                    i * problem.time_step);
}

// Adds scale * (the WindowCost's gradient) into the stacked (Z, u) gradient (n(k+1) + m).
inline void AddGradient(const Problem& problem, const WindowCost& cost, const WindowView& w,
                        const Vector& u, double scale, Vector& z_gradient, Vector& u_gradient) {
  const int n = problem.state_dim(), m = problem.control_dim(), k = problem.num_delays();
  CostDerivatives d;
  d.Resize(n, m, k + 1);
  d.FitCoupling(n, m, cost.coupling());
  std::unique_ptr<CostScratch> scratch = cost.CreateScratch();
  cost.Derivatives(w, u, d, scratch.get());
  for (int j = 0; j <= k; ++j) z_gradient.segment(j * n, n) += scale * d.state_gradient.col(j);
  if (u.size() > 0) u_gradient += scale * d.control_gradient;
}

inline double ValueOf(const WindowCost& cost, const WindowView& w, const Vector& u) {
  std::unique_ptr<CostScratch> scratch = cost.CreateScratch();
  return cost.Value(w, u, scratch.get());
}

}  // namespace certificate_detail

// g of constraint c at step i (sign included), from its own function.
inline double ConstraintValue(const Problem& problem, const Matrix& states, const Matrix& controls,
                              int c, int i) {
  const Constraint& con = problem.constraints[c];
  const WindowView w = certificate_detail::WindowAt(problem, states, i);
  if (i == problem.horizon)
    return con.sign * certificate_detail::ValueOf(*con.terminal, w, Vector());
  return con.sign * certificate_detail::ValueOf(*con.stage, w, controls.col(i));
}

// states: n x (N + 1 + k) as Trajectory::states; controls m x N; table: the solver's
// (Solver::constraints()), its multipliers used and its values compared; tolerance: the one
// that separates active from inactive inequalities (SolverOptions::constraints.tolerance).
inline LagrangianCertificate CertifyFirstOrder(const Problem& problem, const Matrix& states,
                                               const Matrix& controls, const ConstraintTable& table,
                                               double tolerance) {
  using certificate_detail::AddGradient;
  using certificate_detail::WindowAt;
  const int n = problem.state_dim(), m = problem.control_dim(), k = problem.num_delays();
  const int N = problem.horizon, C = static_cast<int>(problem.constraints.size());
  const int nz = n * (k + 1);
  LagrangianCertificate out;

  // Dynamics defect and J.
  {
    std::unique_ptr<ModelScratch> scratch = problem.dynamics->CreateScratch();
    Vector next(n);
    for (int i = 0; i < N; ++i) {
      problem.dynamics->Next(WindowAt(problem, states, i), controls.col(i), next, scratch.get());
      out.dynamics_defect =
          std::max(out.dynamics_defect, (next - states.col(i + 1 + k)).cwiseAbs().maxCoeff());
      out.cost += certificate_detail::ValueOf(*problem.stage_cost, WindowAt(problem, states, i),
                                              controls.col(i));
    }
    out.cost +=
        certificate_detail::ValueOf(*problem.terminal_cost, WindowAt(problem, states, N), Vector());
  }

  // The constraints: values, multipliers, signs, violation.
  for (int c = 0; c < C; ++c) {
    const Constraint& con = problem.constraints[c];
    for (int i = 0; i <= N; ++i) {
      const double lambda = table.multiplier(i, c);
      if (!con.ImposedAt(i, N)) {
        out.unimposed_multiplier = std::max(out.unimposed_multiplier, std::abs(lambda));
        continue;
      }
      const double g = ConstraintValue(problem, states, controls, c, i);
      out.value_mismatch = std::max(out.value_mismatch, std::abs(table.value(i, c) - g));
      const bool inequality = con.type == ConstraintType::kInequality;
      if (!con.hard()) {
        const double over = inequality ? std::max(g, 0.0) : std::abs(g);
        if (con.soft == SoftPenalty::kL2) {
          const double slope = inequality ? 2 * con.soft_weight * over : 2 * con.soft_weight * g;
          out.soft_l2_mismatch = std::max(out.soft_l2_mismatch, std::abs(lambda - slope));
        } else {
          const double low = inequality ? 0.0 : -con.soft_weight;
          out.soft_l1_excess =
              std::max({out.soft_l1_excess, low - lambda, lambda - con.soft_weight});
        }
        continue;
      }
      const double violation = inequality ? std::max(g, 0.0) : std::abs(g);
      if (violation > out.max_violation) {
        out.max_violation = violation;
        out.worst_constraint = c;
        out.worst_constraint_step = i;
      }
      if (!inequality) continue;
      if (g >= -tolerance) {
        ++out.active;
        out.min_active_multiplier = std::min(out.min_active_multiplier, lambda);
      } else {
        ++out.inactive;
        out.max_inactive_multiplier = std::max(out.max_inactive_multiplier, std::abs(lambda));
      }
    }
  }

  // The adjoint pass on Z. ell_i's gradient, i = N first.
  auto stage_gradient = [&](int i, Vector& gz, Vector& gu) {
    gz.setZero(nz);
    gu.setZero(i < N ? m : 0);
    const WindowView w = WindowAt(problem, states, i);
    const Vector u = i < N ? Vector(controls.col(i)) : Vector();
    AddGradient(problem, i < N ? *problem.stage_cost : *problem.terminal_cost, w, u, 1.0, gz, gu);
    for (int c = 0; c < C; ++c) {
      const Constraint& con = problem.constraints[c];
      const double lambda = table.multiplier(i, c);
      if (!con.ImposedAt(i, N) || lambda == 0) continue;
      AddGradient(problem, i < N ? *con.stage : *con.terminal, w, u, lambda * con.sign, gz, gu);
    }
  };
  const std::vector<int>& active = problem.dynamics->active_blocks();
  std::unique_ptr<ModelScratch> scratch = problem.dynamics->CreateScratch();
  Matrix f_jacobian(n, problem.dynamics->stacked_dim());
  Matrix F_z(nz, nz), F_u(nz, m);
  Vector a(nz), gz, gu;
  stage_gradient(N, a, gu);
  out.gradient.setZero(m, N);
  for (int i = N - 1; i >= 0; --i) {
    problem.dynamics->Jacobian(WindowAt(problem, states, i), controls.col(i), f_jacobian,
                               scratch.get());
    F_z.setZero();
    for (size_t p = 0; p < active.size(); ++p)
      F_z.block(0, active[p] * n, n, n) =
          f_jacobian.middleCols(static_cast<Eigen::Index>(p) * n, n);
    for (int j = 1; j <= k; ++j) F_z.block(j * n, (j - 1) * n, n, n).setIdentity();
    F_u.setZero();
    F_u.topRows(n) = f_jacobian.rightCols(m);
    stage_gradient(i, gz, gu);
    out.gradient.col(i) = gu + F_u.transpose() * a;
    a = gz + F_z.transpose() * a;  // a_0 is never used: Z_0 (the history) cannot move
  }

  // Projection by the box and the measure.
  const ControlBounds& box = problem.control_bounds;
  double worst = 0;
  for (int i = 0; i < N; ++i)
    for (int r = 0; r < m; ++r) {
      double g = out.gradient(r, i);
      if (std::isnan(g)) g = std::numeric_limits<double>::infinity();  // never a pass
      const double u = controls(r, i);
      if (box.active()) {
        const bool at_lower = u == box.lower[r], at_upper = u == box.upper[r];
        if (at_lower && at_upper)
          g = 0;
        else if (at_lower)
          g = std::min(g, 0.0);  // descent would go below the bound
        else if (at_upper)
          g = std::max(g, 0.0);
      }
      if (std::abs(g) > worst) {
        worst = std::abs(g);
        out.worst_step = i;
        out.worst_control = r;
      }
    }
  out.stationarity = worst / (1.0 + std::abs(out.cost));
  return out;
}

inline LagrangianCertificate CertifyFirstOrder(const Problem& problem, const Trajectory& traj,
                                               const ConstraintTable& table, double tolerance) {
  return CertifyFirstOrder(problem, traj.states, traj.controls, table, tolerance);
}

}  // namespace ddpd::test
