// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// What a solve reports: an outcome, the rule that ended it, and one record per iteration.

#include <string>
#include <vector>

namespace ddpd {

enum class SolverStatus {
  kConverged,       // a convergence test held
  kIterationLimit,  // max_iterations reached; the last accepted iterate is returned
  kStalled,         // no step could be accepted (line search, Q_uu, mu > mu_max, restarts), or the
                    // convergence tests held at a point that is not stationary (kNotStationary)
  kStopped,         // the iteration callback asked to stop; the last accepted iterate is returned
  kNoFiniteSolution,  // the initial rollout is not finite: nothing usable exists
  // A hard constraint (Problem::constraints) is still violated by more than its tolerance after
  // constraints.max_outer outer iterations, or at the largest penalty; the last iterate is
  // returned (worst_constraint and worst_constraint_step name the worst violation).
  kInfeasible,
  // solver.time_limit was reached; the last accepted iterate is returned
  kTimeLimit
};

enum class TerminationReason {
  kCostChange,  // relative cost change <= cost_tolerance
  kStepSize,    // feed-forward step <= step_tolerance
  kMaxIterations,
  kRegularizationLimit,  // mu > regularization.max
  kLineSearchFailed,     // every step length failed and mu cannot grow (type none)
  kNotPositiveDefinite,  // Q_uu not positive definite and mu cannot grow (type none)
  kNonFiniteInitialRollout,
  kCallbackStop,  // the iteration callback returned IterationDecision::kStop
  // A convergence test held but the exact gradient of J is not small (stationarity >
  // stationarity_tolerance): the model predicted no progress, yet the point is not stationary.
  kNotStationary,
  // A convergence test held and the gradient is small, but the trajectory has unstable explicit
  // Euler steps (SolveDiagnostics), where rounding-level changes move J and its gradient by
  // orders of magnitude: the point cannot be certified.
  kUnstableStep,
  kRestartLimit,  // the backward pass failed RegularizationOptions::kMaxRestarts + 1 times in an
                  // iteration
  kConstraintViolation,  // the outer loop ended with a hard constraint violated (kInfeasible)
  kTimeLimit             // solver.time_limit seconds had passed after an iteration
};

// What an iteration callback tells the solver after seeing a record.
enum class IterationDecision { kContinue, kStop };

struct IterationRecord {
  int iteration = 0;  // 0 is the initial rollout
  double cost = 0;    // J after the iteration
  double expected_reduction = 0;
  double actual_reduction = 0;
  double alpha = 0;      // accepted step length, 0 if none
  double mu = 0;         // regularisation used in the accepted backward pass
  double step_norm = 0;  // max_i |d_i|_inf / (1 + |u_i|_inf)
  double time_s = 0;     // seconds since the solve started
  bool accepted = false;
  int backward_passes = 0;  // including restarts after a failed Cholesky
  int line_search_trials = 0;
  // Wall time of this iteration's phases (seconds): model Jacobians along the new nominal,
  // backward passes (all restarts), line search (closed-loop rollouts).
  double derivatives_s = 0;
  double backward_s = 0;
  double line_search_s = 0;
  // With constraints: the outer iteration this inner iteration belongs to (1, 2, ...), the
  // largest violation of a hard constraint at the iterate, and the largest penalty rho in use.
  // cost is J itself; the reductions and the line search are of the augmented Lagrangian.
  int outer_iteration = 0;
  double constraint_violation = 0;
  double penalty = 0;
};

// What the checks after a solve found along the returned trajectory and policy; plain numbers
// (a Solve allocates nothing), put into words by SolveSummary::Warnings().
struct SolveDiagnostics {
  // Explicit Euler models (DelayedDynamics::explicit_euler_step() > 0): for each step, the
  // eigenvalues z of dt F_x = f_0 - I (f_0 = df/dx_i) give the Euler step's growth |1 + z| of
  // a mode against the exact flow's e^{Re z} over the same dt. A step is unstable when
  // |1 + z| > kUnstableStepGrowth * max(1, e^{Re z}) for some z: it amplifies a mode at least
  // twice as much as the continuous system does, and at least doubles it (docs/algorithm.md).
  int unstable_steps = 0;
  int first_unstable_step = -1;  // i of the first such step, -1 if none
  double worst_step_growth = 0;  // max of |1 + z| / max(1, e^{Re z}) over unstable steps, or 0
  double worst_step_factor = 0;  // |z| of the eigenvalue that gives worst_step_growth
  // max_i of cond(Q~_uu) = max|eig| / min|eig| of the matrix the written policy factored.
  double q_uu_condition = 0;
  // converged although stationarity was above its tolerance: no step was accepted and the
  // unregularised Newton step predicted no decrease (docs/algorithm.md, "Stopping rules").
  bool gradient_at_rounding = false;

  static constexpr double kUnstableStepGrowth = 2.0;
  // Above this, solving with Q~_uu loses 10 of double's 16 digits in d and K.
  static constexpr double kIllConditionedQuu = 1e10;
};

struct SolveSummary {
  SolverStatus status = SolverStatus::kNoFiniteSolution;
  TerminationReason reason = TerminationReason::kNonFiniteInitialRollout;
  double initial_cost = 0;
  double final_cost = 0;
  int iterations = 0;  // iterations performed (records beyond the initial one)
  double solve_time_s = 0;
  double time_limit_s = 0;  // solver.time_limit in effect (0: none), for Message()
  // With control bounds: initial controls moved into the box, (i, c) pairs exactly at a bound at
  // the returned trajectory, and the KKT residual there (ControlBounds::KktResidual, from the
  // returned policy's Q_u).
  int clipped_initial_controls = 0;
  int active_bounds = 0;
  bool gauss_newton_fallback = false;  // the option in effect (auto resolved)
  int gauss_newton_passes = 0;         // backward passes taken without the f_zz terms
  double kkt_residual = 0;             // = stationarity (the name of earlier versions)
  // max_{i,c} |P(g)_{ic}| / (1 + |J|) at the returned trajectory, g the exact gradient of J in
  // the controls (an unregularised adjoint pass, stationarity.hpp), P the projection onto the
  // box (a control at a bound whose gradient pushes outwards counts 0). converged requires it to
  // be at most stationarity_tolerance.
  double stationarity = 0;
  // The mu of the backward pass that computed the written policy: 0 when Q_uu is positive
  // definite at the returned trajectory without regularisation (the exact gains).
  double policy_regularization = 0;
  SolveDiagnostics diagnostics;
  // With constraints (Problem::constraints): the largest violation of a hard constraint at the
  // returned trajectory (max(g, 0) of an inequality, |g| of an equality), the outer iterations
  // run, and where the largest violation is (constraint index and step; -1 when none violates).
  // converged requires constraint_violation <= constraints.tolerance, and stationarity is then
  // that of the Lagrangian J + sum lambda g with the reported multipliers.
  double constraint_violation = 0;
  int outer_iterations = 0;
  int worst_constraint = -1, worst_constraint_step = -1;
  std::vector<IterationRecord> history;
  // Warnings about the model along the returned trajectory that the caller found (e.g. a
  // varying delay clamped to its window); Warnings() lists them after its own.
  std::vector<std::string> model_warnings;

  std::string Message() const;
  // Plain-words warnings from the diagnostics (empty when there is nothing to warn about).
  std::vector<std::string> Warnings() const;
};

const char* ToString(SolverStatus);
const char* ToString(TerminationReason);

}  // namespace ddpd
