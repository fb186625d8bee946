// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Delayed DDP / iLQR solver. Construct once per problem (sizes every buffer), then Solve.
// One iteration: a backward pass along the nominal (restarted with a larger mu when Q~_uu is
// not positive definite), the stopping tests on its step, a line search over closed-loop
// rollouts, and the model Jacobians along the accepted step. After the last iteration the
// policy is recomputed at the returned trajectory, so d, K always belong to the x, u that are
// returned. The method: docs/algorithm.md.

#include <memory>

#include "ddpd/model/problem.hpp"
#include "ddpd/solver/constraint_table.hpp"
#include "ddpd/solver/iteration_callback.hpp"
#include "ddpd/solver/options.hpp"
#include "ddpd/solver/summary.hpp"
#include "ddpd/solver/trajectory.hpp"

namespace ddpd {

class SolverCore;                 // the workspaces and the phases (private to the library)
class AugmentedLagrangianSolver;  // the outer loop for Problem::constraints (private too)

class Solver {
 public:
  using IterationCallback = ddpd::IterationCallback;

  // Throws std::invalid_argument if the problem or the options are invalid.
  Solver(const Problem& problem, const SolverOptions& options);
  ~Solver();
  Solver(Solver&&) noexcept;  // a moved-from Solver may only be destroyed or assigned to
  Solver& operator=(Solver&&) noexcept;
  Solver(const Solver&) = delete;  // one set of workspaces per solver
  Solver& operator=(const Solver&) = delete;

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

  const Trajectory& trajectory() const;
  const Policy& policy() const;
  // Whether policy() was computed at trajectory() (false only if the final backward pass
  // failed at every mu up to regularization.max; the policy then is the last complete pass,
  // computed at the previous iterate).
  bool policy_matches_trajectory() const;
  // With Problem::constraints: their values and multipliers at trajectory() (after a Solve);
  // null for a problem without constraints.
  const ConstraintTable* constraints() const;

 private:
  // Exactly one is set: the constrained outer loop when the problem has constraints.
  std::unique_ptr<SolverCore> core_;
  std::unique_ptr<AugmentedLagrangianSolver> constrained_;
};

}  // namespace ddpd
