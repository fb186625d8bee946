#include "ddpd/solver/solver.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "ddpd/solver/box_control_step.hpp"

namespace ddpd {

namespace {

// Validates before any member touches the problem's models.
const Problem& Checked(const Problem& problem, const SolverOptions& options) {
  const std::string why = problem.Validate() + options.Validate();
  if (!why.empty()) throw std::invalid_argument(why);
  return problem;
}

}  // namespace

Solver::Solver(const Problem& problem, const SolverOptions& options)
    : problem_(Checked(problem, options)), options_(options), rollout_ws_(problem_) {
  const bool dense = options.backend == Backend::kDense;
  if (problem_.control_bounds.active()) {
    // The box step around each backend's own unconstrained step (box_control_step.hpp).
    const int m = problem_.control_dim(), s = (problem_.num_delays() + 1) * problem_.state_dim();
    auto inner = dense ? MakeLltControlStep(m, s) : MakeInverseControlStep(m);
    auto box = MakeBoxControlStep(std::move(inner), problem_.control_bounds, problem_.horizon);
    backward_ = dense ? MakeDenseBackwardPass(problem_, std::move(box))
                      : MakeStructuredBackwardPass(problem_, std::move(box));
  } else {
    backward_ = dense ? MakeDenseBackwardPass(problem_) : MakeStructuredBackwardPass(problem_);
  }
  model_scratch_ = problem.dynamics->CreateScratch();
  jacobians_.assign(problem.horizon, Matrix(problem.state_dim(), problem.dynamics->stacked_dim()));
  nominal_ = Trajectory(problem_);
  candidate_ = Trajectory(problem_);
  expansion_ = Trajectory(problem_);
  policy_ = Policy(problem_);
  trial_policy_ = Policy(problem_);
  fixed_alpha_.assign(1, options_.line_search.alpha);
}

bool Solver::GaussNewtonFallbackInEffect() const {
  const auto fallback = options_.regularization.gauss_newton_fallback;
  return options_.method == Method::kDdp &&
         (fallback == GaussNewtonFallback::kAlways ||
          (fallback == GaussNewtonFallback::kAuto && problem_.control_bounds.active()));
}

bool Solver::FallBackToGaussNewton() const {
  if (!GaussNewtonFallbackInEffect()) return false;
  return options_.regularization.gauss_newton_fallback == GaussNewtonFallback::kAlways ||
         BoundsBind();  // auto: only while some control is at a bound
}

void Solver::ComputeJacobians() {
  for (int i = 0; i < problem_.horizon; ++i)
    problem_.dynamics->Jacobian(nominal_.window(i), nominal_.controls.col(i), jacobians_[i],
                                model_scratch_.get());
}

// Tassa's quadratic schedule: the factor itself grows on repeated failures and shrinks on
// repeated successes.
void Solver::IncreaseMu() {
  const auto& reg = options_.regularization;
  mu_delta_ = std::max(reg.factor, mu_delta_ * reg.factor);
  mu_ = std::max(reg.min, mu_ * mu_delta_);
}

void Solver::DecreaseMu() {
  const auto& reg = options_.regularization;
  mu_delta_ = std::min(1.0 / reg.factor, mu_delta_ / reg.factor);
  mu_ = mu_ * mu_delta_ < reg.min ? 0.0 : mu_ * mu_delta_;
}

bool Solver::BoundsBind() const {
  return problem_.control_bounds.active() &&
         problem_.control_bounds.CountActive(nominal_.controls) > 0;
}

bool Solver::KktSettled(double expected_reduction) const {
  if (!BoundsBind()) return true;
  // A predicted change of a few ulps of J: further steps would only compare rounding noise.
  constexpr double kRoundingLevel = 64 * std::numeric_limits<double>::epsilon();
  if (std::abs(expected_reduction) <= kRoundingLevel * std::abs(nominal_.cost)) return true;
  return problem_.control_bounds.KktResidual(nominal_.controls, policy_.control_gradient) <=
         options_.kkt_tolerance;
}

double Solver::StepNorm() const {
  double norm = 0;
  for (int i = 0; i < problem_.horizon; ++i) {
    const double scale = 1.0 + nominal_.controls.col(i).lpNorm<Eigen::Infinity>();
    norm = std::max(norm, policy_.feedforward.col(i).lpNorm<Eigen::Infinity>() / scale);
  }
  return norm;
}

bool Solver::BackwardPassWithRestarts(IterationRecord& record, TerminationReason& failure) {
  const bool can_regularize = options_.regularization.type != RegularizationType::kNone;
  for (;;) {
    const BackwardPassSettings settings{options_.method, options_.regularization.type, mu_};
    ++record.backward_passes;
    // A pass that fails part-way has overwritten some steps: it writes into trial_policy_,
    // which replaces policy_ only when complete.
    if (backward_->ComputePolicy(nominal_, jacobians_, settings, trial_policy_, expected_)) {
      std::swap(policy_, trial_policy_);
      record.mu = mu_;
      return true;
    }
    if (FallBackToGaussNewton()) {
      const BackwardPassSettings gauss_newton{Method::kIlqr, settings.regularization, mu_};
      ++record.backward_passes;
      ++gauss_newton_passes_;
      if (backward_->ComputePolicy(nominal_, jacobians_, gauss_newton, trial_policy_, expected_)) {
        std::swap(policy_, trial_policy_);
        record.mu = mu_;
        return true;
      }
    }
    record.mu = mu_;
    if (!can_regularize) {
      failure = TerminationReason::kNotPositiveDefinite;
      return false;
    }
    IncreaseMu();
    if (mu_ > options_.regularization.max) {
      record.mu = mu_;
      failure = TerminationReason::kRegularizationLimit;
      return false;
    }
  }
}

// Only inside the box: not while a control of the nominal sits at a bound, and no doubled step
// that clamps more controls than the full step does. The box step is solved for alpha = 1 only,
// and a longer step pushed onto a bound lands the next iterations in backtracking or another
// optimum (measured on the paper CSTR: with only the first rule, |u| <= 0.5 ended at 3x the cost
// for max_alpha = 8 and the asymmetric box at 2.9x for max_alpha = 2). So bounds that never bind
// change nothing, as for the Gauss-Newton fallback. candidate_ always holds the best step so far.
void Solver::ExpandStep(IterationRecord& record) {
  if (BoundsBind()) return;
  const ControlBounds& bounds = problem_.control_bounds;
  const int clamped = bounds.active() ? bounds.CountActive(candidate_.controls) : 0;
  for (double alpha = 2 * record.alpha; alpha <= options_.line_search.max_alpha; alpha *= 2) {
    ++record.line_search_trials;
    if (!RolloutClosedLoop(problem_, nominal_, policy_, alpha, expansion_, rollout_ws_)) return;
    if (!(expansion_.cost < candidate_.cost)) return;
    if (bounds.active() && bounds.CountActive(expansion_.controls) > clamped) return;
    std::swap(candidate_, expansion_);
    record.alpha = alpha;
    record.actual_reduction = nominal_.cost - candidate_.cost;
    record.expected_reduction = expected_.At(alpha);
  }
}

namespace {
using Clock = std::chrono::steady_clock;
double Seconds(Clock::time_point since) { return std::chrono::duration<double>(Clock::now() - since).count(); }
}  // namespace

SolveSummary Solver::Solve(const Matrix& initial_controls, const IterationCallback& callback) {
  return Solve(problem_.initial_history, initial_controls, callback);
}

SolveSummary Solver::Solve(const Matrix& initial_history, const Matrix& initial_controls,
                           const IterationCallback& callback) {
  SolveSummary summary;
  Solve(initial_history, initial_controls, summary, callback);
  return summary;
}

void Solver::Solve(const Matrix& initial_history, const Matrix& initial_controls,
                   SolveSummary& summary, const IterationCallback& callback) {
  const auto start = Clock::now();
  auto elapsed = [&] { return Seconds(start); };
  if (initial_controls.rows() != problem_.control_dim() ||
      initial_controls.cols() != problem_.horizon)
    throw std::invalid_argument("initial controls must be m x N");
  if (initial_history.rows() != problem_.state_dim() ||
      initial_history.cols() != problem_.num_delays() + 1)
    throw std::invalid_argument("initial history must be n x (k+1)");

  std::vector<IterationRecord> records = std::move(summary.history);
  records.clear();  // keeps its capacity
  summary = SolveSummary();
  summary.history = std::move(records);
  policy_matches_ = false;
  // All three trajectories carry the history: they swap roles on every accepted step (and
  // candidate_ with expansion_ on every kept doubling).
  nominal_.SetHistory(initial_history);
  candidate_.SetHistory(initial_history);
  expansion_.SetHistory(initial_history);
  nominal_.controls = initial_controls;
  summary.clipped_initial_controls = problem_.control_bounds.Clip(nominal_.controls);
  backward_->Reset();
  if (!RolloutOpenLoop(problem_, nominal_, rollout_ws_)) {
    summary.status = SolverStatus::kNoFiniteSolution;
    summary.reason = TerminationReason::kNonFiniteInitialRollout;
    summary.solve_time_s = elapsed();
    return;
  }
  summary.initial_cost = summary.final_cost = nominal_.cost;
  IterationRecord initial;
  initial.cost = nominal_.cost;
  initial.accepted = true;
  initial.time_s = elapsed();
  summary.history.reserve(options_.max_iterations + 1);
  summary.history.push_back(initial);
  const bool stop_at_start = callback(initial) == IterationDecision::kStop;

  const bool regularized = options_.regularization.type != RegularizationType::kNone;
  const bool fixed_step = options_.line_search.type == LineSearchType::kFixed;
  mu_ = regularized ? options_.regularization.initial : 0.0;
  mu_delta_ = 1.0;
  gauss_newton_passes_ = 0;
  summary.status = SolverStatus::kIterationLimit;
  summary.reason = TerminationReason::kMaxIterations;
  ComputeJacobians();
  bool policy_current = false;  // policy_ computed at nominal_
  if (stop_at_start) {
    summary.status = SolverStatus::kStopped;
    summary.reason = TerminationReason::kCallbackStop;
  }

  for (int iteration = 1; !stop_at_start && iteration <= options_.max_iterations; ++iteration) {
    IterationRecord record;
    record.iteration = iteration;
    record.cost = nominal_.cost;
    TerminationReason failure{};
    bool stop = false;
    auto phase = Clock::now();
    const bool backward_ok = BackwardPassWithRestarts(record, failure);
    record.backward_s = Seconds(phase);
    if (!backward_ok) {
      summary.status = SolverStatus::kStalled;
      summary.reason = failure;
      stop = true;
    } else {
      policy_current = true;
      record.step_norm = StepNorm();
      record.expected_reduction = expected_.At(1.0);
      if (record.step_norm <= options_.step_tolerance) {
        summary.status = SolverStatus::kConverged;
        summary.reason = TerminationReason::kStepSize;
        stop = true;
      } else if (std::abs(record.expected_reduction) <=
                     options_.cost_tolerance * std::abs(nominal_.cost) &&
                 KktSettled(record.expected_reduction)) {
        // Even the full step predicts a change below rounding: a line search would only
        // compare noise (seen on the CSTR: predicted 1e-19, measured 4e-16).
        summary.status = SolverStatus::kConverged;
        summary.reason = TerminationReason::kCostChange;
        stop = true;
      }
    }

    if (!stop) {
      phase = Clock::now();
      const auto& alphas = fixed_step ? fixed_alpha_ : options_.line_search.alphas;
      for (double alpha : alphas) {
        ++record.line_search_trials;
        if (!RolloutClosedLoop(problem_, nominal_, policy_, alpha, candidate_, rollout_ws_))
          continue;  // a non-finite rollout is rejected, never propagated
        const double actual = nominal_.cost - candidate_.cost;
        const double predicted = expected_.At(alpha);
        // A non-positive prediction happens only at rounding level: then require a decrease.
        const double ratio = predicted > 0 ? actual / predicted : (actual > 0 ? 1.0 : -1.0);
        if (fixed_step || ratio > options_.line_search.min_reduction_ratio) {
          record.accepted = true;
          record.alpha = alpha;
          record.actual_reduction = actual;
          record.expected_reduction = predicted;
          if (!fixed_step && alpha == 1.0) ExpandStep(record);  // the full step only
          break;
        }
      }
      record.line_search_s = Seconds(phase);
      if (record.accepted) {
        std::swap(nominal_, candidate_);  // swaps buffers, no copy
        policy_current = false;
        record.cost = nominal_.cost;
        phase = Clock::now();
        ComputeJacobians();
        record.derivatives_s = Seconds(phase);
        DecreaseMu();
        // With bounds binding the next pass decides (KktSettled needs the gradient there).
        if (std::abs(record.actual_reduction) <= options_.cost_tolerance * std::abs(nominal_.cost) &&
            !BoundsBind()) {
          summary.status = SolverStatus::kConverged;
          summary.reason = TerminationReason::kCostChange;
          stop = true;
        }
      } else if (!regularized) {
        summary.status = SolverStatus::kStalled;
        summary.reason = TerminationReason::kLineSearchFailed;
        stop = true;
      } else {
        IncreaseMu();
        if (mu_ > options_.regularization.max) {
          record.mu = mu_;
          summary.status = SolverStatus::kStalled;
          summary.reason = TerminationReason::kRegularizationLimit;
          stop = true;
        }
      }
    }
    record.time_s = elapsed();
    summary.history.push_back(record);
    summary.iterations = iteration;
    if (callback(record) == IterationDecision::kStop && !stop) {
      summary.status = SolverStatus::kStopped;
      summary.reason = TerminationReason::kCallbackStop;
      stop = true;
    }
    if (stop) break;
  }

  // The returned policy must belong to the returned trajectory.
  if (policy_current) {
    policy_matches_ = true;
  } else {
    IterationRecord scratch_record;
    TerminationReason failure{};
    // Start within the limits, so that "matches" means a pass at an admissible mu.
    mu_ = regularized ? std::min(mu_, options_.regularization.max) : 0.0;
    policy_matches_ = BackwardPassWithRestarts(scratch_record, failure);
  }
  summary.final_cost = nominal_.cost;
  summary.active_bounds = problem_.control_bounds.CountActive(nominal_.controls);
  summary.gauss_newton_fallback = GaussNewtonFallbackInEffect();
  summary.gauss_newton_passes = gauss_newton_passes_;
  summary.kkt_residual =
      problem_.control_bounds.KktResidual(nominal_.controls, policy_.control_gradient);
  summary.solve_time_s = elapsed();
}

const char* ToString(SolverStatus s) {
  switch (s) {
    case SolverStatus::kConverged: return "converged";
    case SolverStatus::kIterationLimit: return "iteration_limit";
    case SolverStatus::kStalled: return "stalled";
    case SolverStatus::kStopped: return "stopped";
    case SolverStatus::kNoFiniteSolution: return "no_finite_solution";
  }
  return "?";
}

const char* ToString(TerminationReason r) {
  switch (r) {
    case TerminationReason::kCostChange: return "cost_change";
    case TerminationReason::kStepSize: return "step_size";
    case TerminationReason::kMaxIterations: return "max_iterations";
    case TerminationReason::kRegularizationLimit: return "regularization_limit";
    case TerminationReason::kLineSearchFailed: return "line_search_failed";
    case TerminationReason::kNotPositiveDefinite: return "q_uu_not_positive_definite";
    case TerminationReason::kNonFiniteInitialRollout: return "non_finite_initial_rollout";
    case TerminationReason::kCallbackStop: return "stopped_by_callback";
  }
  return "?";
}

std::string SolveSummary::Message() const {
  std::ostringstream out;
  out << ToString(status) << " (" << ToString(reason) << ") after " << iterations
      << " iterations";
  switch (reason) {
    case TerminationReason::kCostChange: out << ": relative cost change below tolerance"; break;
    case TerminationReason::kStepSize: out << ": feed-forward step below tolerance"; break;
    case TerminationReason::kMaxIterations: out << ": iteration limit reached"; break;
    case TerminationReason::kRegularizationLimit: out << ": regularisation exceeded its maximum"; break;
    case TerminationReason::kLineSearchFailed: out << ": no step length reduced the cost"; break;
    case TerminationReason::kNotPositiveDefinite: out << ": Q_uu not positive definite (no regularisation)"; break;
    case TerminationReason::kNonFiniteInitialRollout: out << ": the initial rollout is not finite"; break;
    case TerminationReason::kCallbackStop: out << ": the iteration callback asked to stop"; break;
  }
  return out.str();
}

}  // namespace ddpd
