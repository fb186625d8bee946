// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The step of one iteration: closed-loop rollouts of the new policy from the nominal at the
// step lengths of the options, the first whose actual cost reduction is close enough to the
// backward pass's prediction accepted (backtracking), or the one fixed length taken as it is;
// an accepted full step is then expanded (ExpandStep) while doubling it keeps lowering the cost.
// A non-finite rollout is rejected, never propagated.

#include "ddpd/solver/backward_pass.hpp"
#include "ddpd/solver/options.hpp"
#include "ddpd/solver/rollout.hpp"
#include "ddpd/solver/summary.hpp"

namespace ddpd {

class LineSearch {
 public:
  LineSearch() = default;  // to be assigned a sized one
  // Sizes both trial trajectories for problem; problem and options must outlive this object.
  LineSearch(const Problem& problem, const LineSearchOptions& options);

  // Both trial trajectories carry the history (x_0 and before): they swap roles with the
  // nominal on every accepted step, and with each other on every kept doubling.
  void SetHistory(const Matrix& initial_history);

  // Tries the steps from nominal along policy. Counts every rollout in
  // record.line_search_trials; when a step is accepted, sets record.accepted, alpha,
  // actual_reduction and expected_reduction (that step's prediction) and returns true, the step
  // being accepted(). Allocates nothing.
  bool Run(const Trajectory& nominal, const Policy& policy, const ExpectedReduction& expected,
           RolloutWorkspace& workspace, IterationRecord& record);

  // The accepted step's trajectory, for the solver to swap with its nominal.
  Trajectory& accepted() { return candidate_; }

 private:
  void ExpandStep(const Trajectory& nominal, const Policy& policy,
                  const ExpectedReduction& expected, RolloutWorkspace& workspace,
                  IterationRecord& record);

  const Problem* problem_ = nullptr;
  const LineSearchOptions* options_ = nullptr;
  Trajectory candidate_;  // the best step so far
  Trajectory expansion_;  // the doubled step being tried
};

}  // namespace ddpd
