#pragma once
// Delayed DDP / iLQR solver. Construct once per problem (sizes every buffer), then Solve.
// One iteration: model Jacobians along the nominal, a backward pass (restarted with a larger
// mu when Q~_uu is not positive definite), a line search over closed-loop rollouts.
// After the last iteration the policy is recomputed at the returned trajectory, so d, K
// always belong to the x, u that are returned.

#include <functional>
#include <memory>

#include "ddpd/solver/backward_pass.hpp"
#include "ddpd/solver/options.hpp"
#include "ddpd/solver/rollout.hpp"
#include "ddpd/solver/summary.hpp"

namespace ddpd {

class Solver {
 public:
  using IterationCallback = std::function<void(const IterationRecord&)>;

  // Throws std::invalid_argument if the problem or the options are invalid.
  Solver(const Problem& problem, const SolverOptions& options);
  Solver(const Solver&) = delete;  // the passes hold references into this object
  Solver& operator=(const Solver&) = delete;

  // initial_controls: m x N.
  SolveSummary Solve(const Matrix& initial_controls, const IterationCallback& callback = {});

  const Trajectory& trajectory() const { return nominal_; }
  const Policy& policy() const { return policy_; }
  // Whether policy() was computed at trajectory() (false only if the final backward pass
  // failed at every mu up to regularization.max; the policy then is the last complete pass,
  // computed at the previous iterate).
  bool policy_matches_trajectory() const { return policy_matches_; }

 private:
  void ComputeJacobians();
  bool BackwardPassWithRestarts(IterationRecord& record, TerminationReason& failure);
  void IncreaseMu();
  void DecreaseMu();
  double StepNorm() const;

  Problem problem_;
  SolverOptions options_;
  std::unique_ptr<BackwardPass> backward_;
  RolloutWorkspace rollout_ws_;
  std::unique_ptr<ModelScratch> model_scratch_;
  std::vector<Matrix> jacobians_;
  Trajectory nominal_, candidate_;
  Policy policy_;        // the last complete backward pass
  Policy trial_policy_;  // where a backward pass writes until it completes
  ExpectedReduction expected_;
  double mu_ = 0, mu_delta_ = 1;
  bool policy_matches_ = false;
};

}  // namespace ddpd
