// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/solver/solver.hpp"

#include "ddpd/solver/solver_core.hpp"

namespace ddpd {

// A forwarding shell: everything is SolverCore's (solver_core.cpp).
Solver::Solver(const Problem& problem, const SolverOptions& options)
    : core_(std::make_unique<SolverCore>(problem, options)) {}
Solver::~Solver() = default;
Solver::Solver(Solver&&) noexcept = default;
Solver& Solver::operator=(Solver&&) noexcept = default;

SolveSummary Solver::Solve(const Matrix& initial_history, const Matrix& initial_controls,
                           const IterationCallback& callback) {
  return core_->Solve(initial_history, initial_controls, callback);
}
SolveSummary Solver::Solve(const Matrix& initial_controls, const IterationCallback& callback) {
  return core_->Solve(initial_controls, callback);
}
void Solver::Solve(const Matrix& initial_history, const Matrix& initial_controls,
                   SolveSummary& summary, const IterationCallback& callback) {
  core_->Solve(initial_history, initial_controls, summary, callback);
}

const Trajectory& Solver::trajectory() const { return core_->trajectory(); }
const Policy& Solver::policy() const { return core_->policy(); }
bool Solver::policy_matches_trajectory() const { return core_->policy_matches_trajectory(); }
const ConstraintTable* Solver::constraints() const { return nullptr; }  // outer loop: next commit

}  // namespace ddpd
