// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/solver/solver.hpp"

#include "ddpd/constraints/augmented_lagrangian_solver.hpp"
#include "ddpd/solver/solver_core.hpp"

namespace ddpd {

// A forwarding shell: everything is SolverCore's (solver_core.cpp), or, with constraints, the
// outer loop's around one (augmented_lagrangian_solver.cpp).
Solver::Solver(const Problem& problem, const SolverOptions& options) {
  if (problem.constraints.empty())
    core_ = std::make_unique<SolverCore>(problem, options);
  else
    constrained_ = std::make_unique<AugmentedLagrangianSolver>(problem, options);
}
Solver::~Solver() = default;
Solver::Solver(Solver&&) noexcept = default;
Solver& Solver::operator=(Solver&&) noexcept = default;

SolveSummary Solver::Solve(const Matrix& initial_history, const Matrix& initial_controls,
                           const IterationCallback& callback) {
  SolveSummary summary;
  Solve(initial_history, initial_controls, summary, callback);
  return summary;
}
SolveSummary Solver::Solve(const Matrix& initial_controls, const IterationCallback& callback) {
  return Solve(constrained_ ? constrained_->initial_history() : core_->initial_history(),
               initial_controls, callback);
}
void Solver::Solve(const Matrix& initial_history, const Matrix& initial_controls,
                   SolveSummary& summary, const IterationCallback& callback) {
  if (constrained_)
    constrained_->Solve(initial_history, initial_controls, summary, callback);
  else
    core_->Solve(initial_history, initial_controls, summary, callback);
}

const Trajectory& Solver::trajectory() const {
  return constrained_ ? constrained_->trajectory() : core_->trajectory();
}
const Policy& Solver::policy() const {
  return constrained_ ? constrained_->policy() : core_->policy();
}
bool Solver::policy_matches_trajectory() const {
  return constrained_ ? constrained_->policy_matches_trajectory()
                      : core_->policy_matches_trajectory();
}
const ConstraintTable* Solver::constraints() const {
  return constrained_ ? &constrained_->constraints() : nullptr;
}

}  // namespace ddpd
