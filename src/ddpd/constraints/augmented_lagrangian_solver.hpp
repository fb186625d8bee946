// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The augmented-Lagrangian outer loop for Problem::constraints around the (box-)Delayed DDP
// solver (docs/algorithm.md, "Constraints"). Each outer iteration solves the inner problem (J
// plus the AugmentedLagrangianCost terms at the current multipliers and penalties) warm-started
// from the last controls, evaluates every constraint along the result, and then
//   - stops converged when the inner solve converged (its stationarity is that of the Lagrangian
//     with the new multipliers), the largest hard violation is <= tolerance, and no inequality
//     with g < -tolerance keeps a positive multiplier;
//   - otherwise sets every multiplier to its estimate mu* and multiplies the penalty of each
//     hard constraint whose violation is above tolerance and did not fall to violation_ratio of
//     its previous value by penalty_factor (up to max_penalty).
// max_iterations bounds the inner iterations of all outer iterations together; after max_outer
// outer iterations with a hard constraint still violated the status is infeasible.

#include <memory>

#include "ddpd/constraints/augmented_lagrangian_cost.hpp"
#include "ddpd/solver/constraint_table.hpp"
#include "ddpd/solver/iteration_callback.hpp"
#include "ddpd/solver/options.hpp"
#include "ddpd/solver/rollout.hpp"
#include "ddpd/solver/summary.hpp"

namespace ddpd {

class SolverCore;

class AugmentedLagrangianSolver {
 public:
  // Throws std::invalid_argument if the problem or the options are invalid.
  AugmentedLagrangianSolver(const Problem& problem, const SolverOptions& options);
  ~AugmentedLagrangianSolver();

  void Solve(const Matrix& initial_history, const Matrix& initial_controls, SolveSummary& summary,
             const IterationCallback& callback);

  const Matrix& initial_history() const { return problem_.initial_history; }
  const Trajectory& trajectory() const { return result_; }
  const Policy& policy() const;
  bool policy_matches_trajectory() const;
  const ConstraintTable& constraints() const { return table_; }

 private:
  // J and the largest hard violation at the inner solver's current iterate.
  void MeasureIterate(double& cost, double& violation);
  // mu* of every constraint at every imposed step into table_.multiplier, from table_.value;
  // returns max |mu* - lambda| / rho (the outer loop's residual).
  double EstimateMultipliers();
  void UpdatePenalties();  // lambda = mu*, and the penalty rule
  void LocateNonFiniteConstraint(SolveSummary& summary);
  // Relabels an inner record (iteration count, outer iteration, J, violation) into the summary
  // and passes it to the caller's callback.
  IterationDecision OnInnerRecord(const IterationRecord& record);

  Problem problem_;  // with the constraints
  SolverOptions options_;
  std::shared_ptr<AugmentedMultipliers> multipliers_;
  Problem augmented_;  // the inner problem: the costs with the augmented terms
  std::unique_ptr<SolverCore> inner_;
  SolveSummary inner_summary_;
  ConstraintTable table_;
  ConstraintScratches scratches_;
  RolloutWorkspace cost_ws_;          // J of the original problem (its cost scratch)
  Trajectory result_;                 // the returned iterate, with cost = J
  Matrix controls_;                   // the warm start of the next inner solve
  Vector previous_violation_;         // per constraint, of the last outer iteration
  IterationCallback inner_callback_;  // made once: a Solve allocates nothing
  // During a Solve: the caller's summary and callback, the outer iteration, inner iterations
  // of the earlier outer iterations, J of the initial rollout.
  SolveSummary* summary_ = nullptr;
  const IterationCallback* user_callback_ = nullptr;
  int outer_ = 0, iterations_before_ = 0;
  bool stopped_early_ = false, user_stopped_ = false;  // why the inner solve stopped
  double initial_cost_ = 0;
  double time_before_ = 0;  // seconds of the Solve before the current inner solve
};

}  // namespace ddpd
