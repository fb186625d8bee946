// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/constraints/augmented_lagrangian_solver.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "ddpd/solver/solver_core.hpp"

namespace ddpd {
namespace {

using Clock = std::chrono::steady_clock;

// The relative change of the augmented Lagrangian at which an inner solve far from feasibility
// stops (OnInnerRecord). Measured on the paper CSTR with x4 <= 0.02 (and x2 <= 0.005) at
// tau = 0.5 and 1.0 with initial_penalty 100: 1e-6 keeps every case at 6-7 outer iterations;
// 1e-4 and 1e-3 took 9 and twice the inner iterations at tau = 1.0 (docs/performance.md,
// "Constraints").
constexpr double kLooseCostTolerance = 1e-6;

Problem Augmented(const Problem& problem, const std::shared_ptr<const AugmentedMultipliers>& m) {
  Problem p = problem;
  const int n = problem.state_dim(), u = problem.control_dim(), k = problem.num_delays();
  p.stage_cost =
      std::make_shared<AugmentedLagrangianCost>(problem.stage_cost, problem.constraints, false, n,
                                                u, k, problem.horizon, problem.time_step, m);
  p.terminal_cost =
      std::make_shared<AugmentedLagrangianCost>(problem.terminal_cost, problem.constraints, true, n,
                                                u, k, problem.horizon, problem.time_step, m);
  p.constraints.clear();  // the inner solve is plain (box-)DDP on the augmented costs
  return p;
}

const Problem& Validated(const Problem& problem) {
  if (const std::string why = problem.Validate(); !why.empty()) throw std::invalid_argument(why);
  return problem;
}

}  // namespace

AugmentedLagrangianSolver::AugmentedLagrangianSolver(const Problem& problem,
                                                     const SolverOptions& options)
    : problem_(Validated(problem)),
      options_(options),
      multipliers_(std::make_shared<AugmentedMultipliers>()),
      augmented_(Augmented(problem_, multipliers_)),
      inner_(std::make_unique<SolverCore>(augmented_, options)),
      scratches_(problem_),
      cost_ws_(problem_),
      result_(problem_) {
  if (const std::string why = options.Validate(); !why.empty()) throw std::invalid_argument(why);
  const int C = static_cast<int>(problem_.constraints.size());
  multipliers_->lambda.setZero(problem_.horizon + 1, C);
  multipliers_->penalty.setZero(C);
  ResizeConstraintTable(problem_, table_);
  controls_.setZero(problem_.control_dim(), problem_.horizon);
  previous_violation_.setZero(C);
  inner_summary_.history.reserve(options_.max_iterations + 1);
  inner_callback_ =
      IterationCallback([this](const IterationRecord& r) { return OnInnerRecord(r); });
}

AugmentedLagrangianSolver::~AugmentedLagrangianSolver() = default;

const Policy& AugmentedLagrangianSolver::policy() const { return inner_->policy(); }
bool AugmentedLagrangianSolver::policy_matches_trajectory() const {
  return inner_->policy_matches_trajectory();
}

void AugmentedLagrangianSolver::MeasureIterate(double& cost, double& violation) {
  const Trajectory& traj = inner_->trajectory();
  cost = TrajectoryCost(problem_, traj, cost_ws_);
  EvaluateConstraints(problem_, traj, scratches_, table_);
  violation = table_.WorstViolation(problem_).violation;
}

IterationDecision AugmentedLagrangianSolver::OnInnerRecord(const IterationRecord& r) {
  // An inner solve's initial rollout repeats the last iterate of the previous one.
  if (outer_ > 1 && r.iteration == 0) return IterationDecision::kContinue;
  IterationRecord record = r;
  record.iteration += iterations_before_;
  record.time_s += time_before_;  // since the constrained solve started, as the iterations
  record.outer_iteration = outer_;
  MeasureIterate(record.cost, record.constraint_violation);
  record.penalty = 0;
  for (int c = 0; c < static_cast<int>(problem_.constraints.size()); ++c)
    if (problem_.constraints[c].soft != SoftPenalty::kL2)
      record.penalty = std::max(record.penalty, multipliers_->penalty[c]);
  if (outer_ == 1 && r.iteration == 0) initial_cost_ = record.cost;
  summary_->history.push_back(record);
  user_stopped_ = (*user_callback_)(record) == IterationDecision::kStop;
  if (user_stopped_) return IterationDecision::kStop;
  // While the iterate is far from feasible, polishing the inner minimum to cost_tolerance only
  // delays the next multiplier update: stop once an accepted step changes the augmented
  // Lagrangian by less than kLooseCostTolerance (relative). Never while every constraint holds
  // to 100 tolerances, so the last inner solve is always a full one.
  if (record.constraint_violation > 100 * options_.constraints.tolerance && r.accepted &&
      r.iteration > 0 && std::abs(r.actual_reduction) <= kLooseCostTolerance * std::abs(r.cost)) {
    stopped_early_ = true;
    return IterationDecision::kStop;
  }
  return IterationDecision::kContinue;
}

double AugmentedLagrangianSolver::EstimateMultipliers() {
  double residual = 0;
  for (int c = 0; c < table_.num_constraints(); ++c) {
    const Constraint& con = problem_.constraints[c];
    const double rho = multipliers_->penalty[c];
    for (int i = 0; i <= problem_.horizon; ++i) {
      if (!table_.imposed(i, c)) continue;
      const double lambda = multipliers_->lambda(i, c);
      const PenaltyTerm t = Penalize(con, table_.value(i, c), lambda, rho);
      table_.multiplier(i, c) = t.multiplier;
      // |mu* - lambda| / rho: the violation of an active or violated constraint, and for an
      // inactive inequality min(-g, lambda / rho), so it is small only when the multiplier of a
      // constraint that does not hold with equality is (nearly) zero.
      if (con.soft != SoftPenalty::kL2)
        residual = std::max(residual, std::abs(t.multiplier - lambda) / rho);
    }
  }
  return residual;
}

void AugmentedLagrangianSolver::UpdatePenalties() {
  const ConstraintOptions& o = options_.constraints;
  for (int c = 0; c < table_.num_constraints(); ++c) {
    const Constraint& con = problem_.constraints[c];
    if (con.soft == SoftPenalty::kL2) continue;
    for (int i = 0; i <= problem_.horizon; ++i)
      if (table_.imposed(i, c)) multipliers_->lambda(i, c) = table_.multiplier(i, c);
    if (!con.hard()) continue;
    double violation = 0;
    for (int i = 0; i <= problem_.horizon; ++i)
      violation = std::max(violation, table_.Violation(problem_, i, c));
    if (violation > o.tolerance && violation > o.violation_ratio * previous_violation_[c])
      multipliers_->penalty[c] =
          std::min(multipliers_->penalty[c] * o.penalty_factor, o.max_penalty);
    previous_violation_[c] = violation;
  }
}

// The rollout of the initial controls is finite for the plain problem but a constraint is not
// (sqrt of a negative, say): name the first such constraint and step, where the states are.
void AugmentedLagrangianSolver::LocateNonFiniteConstraint(SolveSummary& summary) {
  const Trajectory& traj = inner_->trajectory();
  // The rollout stopped at the first non-finite step; columns past it may be stale, but the
  // first non-finite g is at or before it.
  EvaluateConstraints(problem_, traj, scratches_, table_);
  for (int i = 0; i <= problem_.horizon; ++i) {
    if (!traj.window(i).block(0).allFinite()) return;  // the dynamics diverged first
    for (int c = 0; c < table_.num_constraints(); ++c)
      if (table_.imposed(i, c) && !std::isfinite(table_.value(i, c))) {
        summary.worst_constraint = c;
        summary.worst_constraint_step = i;
        return;
      }
  }
}

void AugmentedLagrangianSolver::Solve(const Matrix& initial_history, const Matrix& initial_controls,
                                      SolveSummary& summary, const IterationCallback& callback) {
  const auto start = Clock::now();
  std::vector<IterationRecord> records = std::move(summary.history);
  records.clear();  // keeps its capacity
  summary = SolveSummary();
  summary.history = std::move(records);
  summary.history.reserve(options_.max_iterations + 1);
  summary_ = &summary;
  user_callback_ = &callback;

  const ConstraintOptions& o = options_.constraints;
  multipliers_->lambda.setZero();
  multipliers_->penalty.setConstant(o.initial_penalty);
  previous_violation_.setConstant(std::numeric_limits<double>::infinity());
  controls_ = initial_controls;
  iterations_before_ = 0;
  initial_cost_ = 0;
  int clipped = 0;
  SolverStatus status = SolverStatus::kIterationLimit;
  TerminationReason reason = TerminationReason::kMaxIterations;
  ConstraintTable::Worst worst;
  for (outer_ = 1;; ++outer_) {
    inner_->SetMaxIterations(options_.max_iterations - iterations_before_);
    if (options_.time_limit > 0)  // the rest of the solve's time (a tiny positive rest stops it)
      inner_->SetTimeLimit(std::max(
          options_.time_limit - std::chrono::duration<double>(Clock::now() - start).count(),
          1e-300));
    // Later inner solves start from the last mu (the first one is the plain solve, so that
    // constraints that never bind change nothing).
    inner_->SetInitialMu(outer_ > 1 ? inner_->mu() : options_.regularization.initial);
    stopped_early_ = user_stopped_ = false;
    time_before_ = std::chrono::duration<double>(Clock::now() - start).count();
    inner_->Solve(initial_history, controls_, inner_summary_, inner_callback_);
    if (outer_ == 1) clipped = inner_summary_.clipped_initial_controls;
    status = inner_summary_.status;
    reason = inner_summary_.reason;
    if (status == SolverStatus::kNoFiniteSolution) {
      LocateNonFiniteConstraint(summary);
      break;
    }
    iterations_before_ += inner_summary_.iterations;
    EvaluateConstraints(problem_, inner_->trajectory(), scratches_, table_);
    const double residual = EstimateMultipliers();
    worst = table_.WorstViolation(problem_);
    const bool feasible = worst.violation <= o.tolerance;
    const bool settled = residual <= o.tolerance;
    if (status == SolverStatus::kConverged && feasible && settled) break;
    // The caller's callback asked to stop (an MPC step's iteration budget), also when its
    // inner solve ended on its own at the same record.
    if (user_stopped_) {
      status = SolverStatus::kStopped;
      reason = TerminationReason::kCallbackStop;
      break;
    }
    if (status == SolverStatus::kTimeLimit) break;
    if (iterations_before_ >= options_.max_iterations) {
      status = SolverStatus::kIterationLimit;
      reason = TerminationReason::kMaxIterations;
      break;
    }
    if (status == SolverStatus::kStalled && feasible && settled) break;  // no update can help
    if (outer_ == o.max_outer) {
      status = feasible ? SolverStatus::kStalled : SolverStatus::kInfeasible;
      reason = TerminationReason::kConstraintViolation;
      break;
    }
    UpdatePenalties();
    controls_ = inner_->trajectory().controls;
  }

  const SolveSummary& in = inner_summary_;
  summary.status = status;
  summary.reason = reason;
  summary.clipped_initial_controls = clipped;
  summary.outer_iterations = outer_;
  summary.time_limit_s = options_.time_limit;
  summary.iterations = iterations_before_;
  if (status != SolverStatus::kNoFiniteSolution) {
    const Trajectory& traj = inner_->trajectory();
    result_.states = traj.states;
    result_.controls = traj.controls;
    result_.cost = TrajectoryCost(problem_, result_, cost_ws_);
    summary.initial_cost = initial_cost_;
    summary.final_cost = result_.cost;
    summary.active_bounds = in.active_bounds;
    summary.gauss_newton_fallback = in.gauss_newton_fallback;
    summary.gauss_newton_passes = in.gauss_newton_passes;
    summary.kkt_residual = in.kkt_residual;
    summary.stationarity = in.stationarity;
    summary.policy_regularization = in.policy_regularization;
    summary.diagnostics = in.diagnostics;
    summary.constraint_violation = worst.violation;
    summary.worst_constraint = worst.constraint;
    summary.worst_constraint_step = worst.step;
  }
  summary.solve_time_s = std::chrono::duration<double>(Clock::now() - start).count();
  summary_ = nullptr;
  user_callback_ = nullptr;
}

}  // namespace ddpd
