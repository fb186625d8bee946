// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// What a solve reports: an outcome, the rule that ended it, and one record per iteration.

#include <string>
#include <vector>

namespace ddpd {

enum class SolverStatus {
  kConverged,        // a convergence test held
  kIterationLimit,   // max_iterations reached; the last accepted iterate is returned
  kStalled,          // no step could be accepted (line search, Q_uu, or mu > mu_max)
  kStopped,          // the iteration callback asked to stop; the last accepted iterate is returned
  kNoFiniteSolution  // the initial rollout is not finite: nothing usable exists
};

enum class TerminationReason {
  kCostChange,  // relative cost change <= cost_tolerance
  kStepSize,    // feed-forward step <= step_tolerance
  kMaxIterations,
  kRegularizationLimit,  // mu > regularization.max
  kLineSearchFailed,     // every step length failed and mu cannot grow (type none)
  kNotPositiveDefinite,  // Q_uu not positive definite and mu cannot grow (type none)
  kNonFiniteInitialRollout,
  kCallbackStop  // the iteration callback returned IterationDecision::kStop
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
};

struct SolveSummary {
  SolverStatus status = SolverStatus::kNoFiniteSolution;
  TerminationReason reason = TerminationReason::kNonFiniteInitialRollout;
  double initial_cost = 0;
  double final_cost = 0;
  int iterations = 0;  // iterations performed (records beyond the initial one)
  double solve_time_s = 0;
  // With control bounds: initial controls moved into the box, (i, c) pairs exactly at a bound at
  // the returned trajectory, and the KKT residual there (ControlBounds::KktResidual, from the
  // returned policy's Q_u).
  int clipped_initial_controls = 0;
  int active_bounds = 0;
  bool gauss_newton_fallback = false;  // the option in effect (auto resolved)
  int gauss_newton_passes = 0;         // backward passes taken without the f_zz terms
  double kkt_residual = 0;
  std::vector<IterationRecord> history;

  std::string Message() const;
};

const char* ToString(SolverStatus);
const char* ToString(TerminationReason);

}  // namespace ddpd
