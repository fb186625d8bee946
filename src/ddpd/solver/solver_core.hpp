// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The solver itself, behind ddpd::Solver (include/ddpd/solver/solver.hpp), which holds one and
// forwards to it: its members are the passes' and the line search's workspaces, which are
// private to the library, so the public class's layout does not depend on them.
// One iteration: a backward pass along the nominal (restarted with a larger mu when Q~_uu is
// not positive definite), the stopping tests on its step, a line search over closed-loop
// rollouts (line_search.hpp), and the model Jacobians along the accepted step.
// After the last iteration the policy is recomputed at the returned trajectory, so d, K
// always belong to the x, u that are returned.

#include <memory>
#include <optional>

#include "ddpd/solver/backward_pass.hpp"
#include "ddpd/solver/iteration_callback.hpp"
#include "ddpd/solver/line_search.hpp"
#include "ddpd/solver/options.hpp"
#include "ddpd/solver/rollout.hpp"
#include "ddpd/solver/stationarity.hpp"
#include "ddpd/solver/summary.hpp"

namespace ddpd {

class SolverCore {
 public:
  // Throws std::invalid_argument if the problem or the options are invalid.
  SolverCore(const Problem& problem, const SolverOptions& options);
  SolverCore(const SolverCore&) = delete;  // the passes hold references into this object
  SolverCore& operator=(const SolverCore&) = delete;

  // initial_history: n x (k+1), newest first (as Problem::initial_history); initial_controls:
  // m x N. Re-entrant: every Solve starts from these arguments alone (nothing of an earlier
  // Solve carries over) in the buffers sized by the constructor, so solving again on the same
  // Solver gives the bits of a fresh one and allocates nothing inside its iterations.
  SolveSummary Solve(const Matrix& initial_history, const Matrix& initial_controls,
                     const IterationCallback& callback = {});
  // The same from the problem's initial history.
  SolveSummary Solve(const Matrix& initial_controls, const IterationCallback& callback = {});
  // The same into an existing summary, whose history's capacity is reused: once it holds
  // max_iterations + 1 records, such a Solve allocates nothing at all (for repeated solves).
  void Solve(const Matrix& initial_history, const Matrix& initial_controls, SolveSummary& summary,
             const IterationCallback& callback = {});

  // The iteration limit of the next Solves (the constrained outer loop shares one budget
  // among its inner solves).
  void SetMaxIterations(int max_iterations) { options_.max_iterations = max_iterations; }
  // ... and the time limit of the next Solves (the outer loop gives each inner solve the rest).
  void SetTimeLimit(double seconds) { options_.time_limit = seconds; }
  // mu of the first pass (the constrained outer loop starts an inner solve from the previous
  // one's last mu).
  void SetInitialMu(double mu) { options_.regularization.initial = mu; }
  double mu() const { return mu_; }

  const Matrix& initial_history() const { return problem_.initial_history; }
  const Trajectory& trajectory() const { return nominal_; }
  const Policy& policy() const { return policy_; }
  // Whether policy() was computed at trajectory() (false only if the final backward pass
  // failed at every mu up to regularization.max; the policy then is the last complete pass,
  // computed at the previous iterate).
  bool policy_matches_trajectory() const { return policy_matches_; }

 private:
  // How a solve ends.
  struct Termination {
    SolverStatus status;
    TerminationReason reason;
  };

  // The phases of Solve, in order.
  void CheckArguments(const Matrix& initial_history, const Matrix& initial_controls) const;
  bool Start(const Matrix& initial_history, const Matrix& initial_controls, SolveSummary& summary);
  std::optional<Termination> Iterate(IterationRecord& record, bool& policy_current);
  void Finish(bool policy_current, SolveSummary& summary);
  // The phases of an iteration.
  void ComputeJacobians();  // the derivatives along the nominal
  // measure: record cond(Q~_uu) of the pass in q_uu_condition_ (only the written policy's).
  bool BackwardPassWithRestarts(IterationRecord& record, TerminationReason& failure,
                                bool measure = false);
  bool RunBackwardPass(const BackwardPassSettings& settings, bool measure);
  std::optional<Termination> StopBeforeStep(IterationRecord& record);
  // converged for a test that held, unless the exact gradient at the nominal says the point is
  // not stationary (then stalled, not_stationary).
  Termination Converged(TerminationReason reason);
  // A test held above the stationarity tolerance and the line search found no step: converged
  // if an unregularised Newton step predicts no decrease either (the gradient is the rounding
  // of an ill-conditioned J, recorded for a warning), else stalled, not_stationary.
  Termination SettleWithoutStep(const Termination& unsettled);
  double NominalStationarity();  // of nominal_, its gradient computed once per nominal
  void RecomputeFinalPolicy(bool policy_current);
  std::optional<Termination> AcceptStep(IterationRecord& record);
  std::optional<Termination> RejectStep(IterationRecord& record);

  void ResetRegularization();  // mu and the fallback's count, as at the start of a solve
  void IncreaseMu();
  void DecreaseMu();
  double StepNorm() const;
  bool KktSettled(double expected_reduction) const;
  bool BoundsBind() const;  // some control of nominal_ at a bound
  bool Regularized() const;

  Problem problem_;
  SolverOptions options_;
  std::unique_ptr<BackwardPass> backward_;
  RolloutWorkspace rollout_ws_;
  std::unique_ptr<ModelScratch> model_scratch_;
  std::vector<Matrix> jacobians_;
  Trajectory nominal_;
  LineSearch line_search_;
  Policy policy_;        // the last complete backward pass
  Policy trial_policy_;  // where a backward pass writes until it completes
  ExpectedReduction expected_;
  double mu_ = 0, mu_delta_ = 1;
  bool GaussNewtonFallbackInEffect() const;  // the option, auto resolved for this problem
  bool FallBackToGaussNewton() const;        // ... and for the current nominal
  int gauss_newton_passes_ = 0;
  bool policy_matches_ = false;
  FinalChecks checks_;
  bool gradient_current_ = false;  // checks_ holds the gradient at nominal_
  bool euler_current_ = false;     // euler_ was checked at nominal_
  SolveDiagnostics euler_;
  const SolveDiagnostics& NominalEulerSteps();
  double stationarity_ = 0;
  TerminationReason held_reason_{};    // the test that last held in Converged()
  bool gradient_at_rounding_ = false;  // SettleWithoutStep accepted a large gradient
  // Of the pass that computed policy_: its mu, whether it was a Gauss-Newton fallback pass,
  // and cond(Q~_uu) if it was measured (negative otherwise).
  double policy_mu_ = 0, policy_condition_ = -1, q_uu_condition_ = 0;
  bool policy_gauss_newton_ = false;
};

}  // namespace ddpd
