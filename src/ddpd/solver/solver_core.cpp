// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/solver/solver_core.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "ddpd/solver/box_control_step.hpp"
#include "ddpd/solver/workspace_size.hpp"

namespace ddpd {

namespace {

// Validates before any member touches the problem's models.
const Problem& Checked(const Problem& problem, const SolverOptions& options) {
  const std::string why = problem.Validate() + options.Validate();
  if (!why.empty()) throw std::invalid_argument(why);
  return problem;
}

}  // namespace

SolverCore::SolverCore(const Problem& problem, const SolverOptions& options)
    : problem_(Checked(problem, options)),
      options_(options),
      rollout_ws_(problem_),
      checks_(problem_) {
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
  // Right after the nominal, which the rollouts read while they write these (the order of the
  // allocations, hence the buffers' relative addresses, is that of the measured builds).
  line_search_ = LineSearch(problem_, options_.line_search);
  policy_ = Policy(problem_);
  trial_policy_ = Policy(problem_);
}

SolverDimensions SolverDimensions::Of(const Problem& problem) {
  SolverDimensions d;
  d.n = problem.state_dim();
  d.m = problem.control_dim();
  d.k = problem.num_delays();
  d.horizon = problem.horizon;
  d.active_blocks = problem.dynamics->num_active();
  d.bounded = problem.control_bounds.active();
  return d;
}

// The constructor's buffers above, part by part: the copies of the problem (its initial history
// and bounds) and of the options (the step lengths), the backward pass with its control step, the
// Jacobians, three trajectories (the nominal and the line search's two), two policies and the
// rollout workspace.
WorkspaceSize SolverWorkspace(const SolverDimensions& d, const SolverOptions& options) {
  const double alphas = static_cast<double>(options.line_search.alphas.size());
  WorkspaceSize size{d.n * (d.k + 1) + (d.bounded ? 2 * d.m : 0) + alphas, 0,
                     d.bounded ? 4.0 : 2.0};
  const bool dense = options.backend == Backend::kDense;
  size += dense ? DenseBackwardPassWorkspace(d) + LltControlStepWorkspace(d)
                : StructuredBackwardPassWorkspace(d) + InverseControlStepWorkspace(d);
  if (d.bounded) size += BoxControlStepWorkspace(d);
  size += WorkspaceSize{d.horizon * d.n * d.stacked(), d.horizon * sizeof(Matrix), d.horizon + 1};
  size += 3 * TrajectoryWorkspace(d) + 2 * PolicyWorkspace(d) + RolloutWorkspaceSize(d);
  size += FinalChecksWorkspace(d);
  return size;
}

bool SolverCore::GaussNewtonFallbackInEffect() const {
  const auto fallback = options_.regularization.gauss_newton_fallback;
  return options_.method == Method::kDdp &&
         (fallback == GaussNewtonFallback::kAlways ||
          (fallback == GaussNewtonFallback::kAuto && problem_.control_bounds.active()));
}

bool SolverCore::FallBackToGaussNewton() const {
  if (!GaussNewtonFallbackInEffect()) return false;
  return options_.regularization.gauss_newton_fallback == GaussNewtonFallback::kAlways ||
         BoundsBind();  // auto: only while some control is at a bound
}

void SolverCore::ComputeJacobians() {
  for (int i = 0; i < problem_.horizon; ++i)
    problem_.dynamics->Jacobian(nominal_.window(i), nominal_.controls.col(i), jacobians_[i],
                                model_scratch_.get());
}

void SolverCore::ResetRegularization() {
  mu_ = Regularized() ? options_.regularization.initial : 0.0;
  mu_delta_ = 1.0;
  gauss_newton_passes_ = 0;
}

// Tassa's quadratic schedule: the factor itself grows on repeated failures and shrinks on
// repeated successes.
void SolverCore::IncreaseMu() {
  const auto& reg = options_.regularization;
  mu_delta_ = std::max(reg.factor, mu_delta_ * reg.factor);
  mu_ = std::max(reg.min, mu_ * mu_delta_);
}

void SolverCore::DecreaseMu() {
  const auto& reg = options_.regularization;
  mu_delta_ = std::min(1.0 / reg.factor, mu_delta_ / reg.factor);
  mu_ = mu_ * mu_delta_ < reg.min ? 0.0 : mu_ * mu_delta_;
}

bool SolverCore::BoundsBind() const {
  return problem_.control_bounds.active() &&
         problem_.control_bounds.CountActive(nominal_.controls) > 0;
}

bool SolverCore::KktSettled(double expected_reduction) const {
  if (!BoundsBind()) return true;
  // A predicted change of a few ulps of J: further steps would only compare rounding noise.
  constexpr double kRoundingLevel = 64 * std::numeric_limits<double>::epsilon();
  if (std::abs(expected_reduction) <= kRoundingLevel * std::abs(nominal_.cost)) return true;
  return problem_.control_bounds.KktResidual(nominal_.controls, policy_.control_gradient) <=
         options_.kkt_tolerance;
}

double SolverCore::StepNorm() const {
  double norm = 0;
  for (int i = 0; i < problem_.horizon; ++i) {
    const double scale = 1.0 + nominal_.controls.col(i).lpNorm<Eigen::Infinity>();
    norm = std::max(norm, policy_.feedforward.col(i).lpNorm<Eigen::Infinity>() / scale);
  }
  return norm;
}

// One pass at settings into trial_policy_, which replaces policy_ if it completes (a pass that
// fails part-way has overwritten some steps).
bool SolverCore::RunBackwardPass(const BackwardPassSettings& settings, bool measure) {
  BackwardPassSettings run = settings;
  const bool record_condition = measure;
  run.q_uu_condition = record_condition ? &q_uu_condition_ : nullptr;
  if (!backward_->ComputePolicy(nominal_, jacobians_, run, trial_policy_, expected_)) return false;
  std::swap(policy_, trial_policy_);
  policy_mu_ = settings.mu;
  policy_gauss_newton_ = settings.method != options_.method;
  policy_condition_ = record_condition ? q_uu_condition_ : -1;
  return true;
}

bool SolverCore::BackwardPassWithRestarts(IterationRecord& record, TerminationReason& failure,
                                          bool measure) {
  const bool can_regularize = Regularized();
  for (int restarts = 0;; ++restarts) {
    const BackwardPassSettings settings{options_.method, options_.regularization.type, mu_};
    ++record.backward_passes;
    if (RunBackwardPass(settings, measure)) {
      record.mu = mu_;
      return true;
    }
    if (FallBackToGaussNewton()) {
      const BackwardPassSettings gauss_newton{Method::kIlqr, settings.regularization, mu_};
      ++record.backward_passes;
      ++gauss_newton_passes_;
      if (RunBackwardPass(gauss_newton, measure)) {
        record.mu = mu_;
        return true;
      }
    }
    record.mu = mu_;
    if (!can_regularize) {
      failure = TerminationReason::kNotPositiveDefinite;
      return false;
    }
    if (restarts >= RegularizationOptions::kMaxRestarts) {
      failure = TerminationReason::kRestartLimit;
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

const SolveDiagnostics& SolverCore::NominalEulerSteps() {
  if (!euler_current_) {
    checks_.CheckEulerSteps(jacobians_, euler_);
    euler_current_ = true;
  }
  return euler_;
}

double SolverCore::NominalStationarity() {
  if (!gradient_current_) {
    checks_.Gradient(nominal_, jacobians_);
    stationarity_ = checks_.Stationarity(nominal_);
    gradient_current_ = true;
  }
  return stationarity_;
}

SolverCore::Termination SolverCore::Converged(TerminationReason reason) {
  held_reason_ = reason;
  if (NominalStationarity() > options_.stationarity_tolerance)
    return Termination{SolverStatus::kStalled, TerminationReason::kNotStationary};
  // Where explicit Euler is unstable, rounding-level changes of the trajectory move J's gradient
  // by orders of magnitude (docs/algorithm.md, "Stopping rules"): no test certifies such a point.
  if (NominalEulerSteps().unstable_steps > 0)
    return Termination{SolverStatus::kStalled, TerminationReason::kUnstableStep};
  return Termination{SolverStatus::kConverged, reason};
}

SolverCore::Termination SolverCore::SettleWithoutStep(const Termination& unsettled) {
  if (unsettled.reason != TerminationReason::kNotStationary) return unsettled;
  // On an open-loop unstable system over a long horizon (the CSTR at N = 400) J curves so much
  // along some control directions that the exact gradient of the optimum in double precision is
  // 1e7 and more, while the Newton step predicts a change of 1e-30: no representable control
  // lowers J. A heavily regularised pass would predict no change anywhere, so only the
  // unregularised one may decide.
  if (policy_mu_ != 0 || policy_gauss_newton_) {
    const BackwardPassSettings exact{options_.method, options_.regularization.type, 0.0};
    if (!RunBackwardPass(exact, true)) return unsettled;
  }
  if (std::abs(expected_.At(1.0)) > options_.cost_tolerance * std::abs(nominal_.cost))
    return unsettled;
  if (NominalEulerSteps().unstable_steps > 0)
    return Termination{SolverStatus::kStalled, TerminationReason::kUnstableStep};
  gradient_at_rounding_ = true;
  return Termination{SolverStatus::kConverged, held_reason_};
}

namespace {
using Clock = std::chrono::steady_clock;
double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}
}  // namespace

SolveSummary SolverCore::Solve(const Matrix& initial_controls, const IterationCallback& callback) {
  return Solve(problem_.initial_history, initial_controls, callback);
}

SolveSummary SolverCore::Solve(const Matrix& initial_history, const Matrix& initial_controls,
                               const IterationCallback& callback) {
  SolveSummary summary;
  Solve(initial_history, initial_controls, summary, callback);
  return summary;
}

bool SolverCore::Regularized() const {
  return options_.regularization.type != RegularizationType::kNone;
}

void SolverCore::Solve(const Matrix& initial_history, const Matrix& initial_controls,
                       SolveSummary& summary, const IterationCallback& callback) {
  const auto start = Clock::now();
  CheckArguments(initial_history, initial_controls);
  if (!Start(initial_history, initial_controls, summary)) {
    summary.solve_time_s = Seconds(start);
    return;
  }
  IterationRecord initial;
  initial.cost = nominal_.cost;
  initial.accepted = true;
  initial.time_s = Seconds(start);
  summary.history.reserve(options_.max_iterations + 1);
  summary.history.push_back(initial);
  const bool stop_at_start = callback(initial) == IterationDecision::kStop;

  ResetRegularization();
  ComputeJacobians();
  bool policy_current = false;  // policy_ computed at nominal_
  summary.status = stop_at_start ? SolverStatus::kStopped : SolverStatus::kIterationLimit;
  summary.reason =
      stop_at_start ? TerminationReason::kCallbackStop : TerminationReason::kMaxIterations;

  for (int iteration = 1; !stop_at_start && iteration <= options_.max_iterations; ++iteration) {
    IterationRecord record;
    record.iteration = iteration;
    record.cost = nominal_.cost;
    std::optional<Termination> end = Iterate(record, policy_current);
    record.time_s = Seconds(start);
    summary.history.push_back(record);
    summary.iterations = iteration;
    if (callback(record) == IterationDecision::kStop && !end)
      end = Termination{SolverStatus::kStopped, TerminationReason::kCallbackStop};
    if (!end && options_.time_limit > 0 && Seconds(start) >= options_.time_limit)
      end = Termination{SolverStatus::kTimeLimit, TerminationReason::kTimeLimit};
    if (end) {
      summary.status = end->status;
      summary.reason = end->reason;
      break;
    }
  }
  Finish(policy_current, summary);
  summary.time_limit_s = options_.time_limit;
  summary.solve_time_s = Seconds(start);
}

void SolverCore::CheckArguments(const Matrix& initial_history,
                                const Matrix& initial_controls) const {
  if (initial_controls.rows() != problem_.control_dim() ||
      initial_controls.cols() != problem_.horizon)
    throw std::invalid_argument("initial controls must be m x N");
  if (initial_history.rows() != problem_.state_dim() ||
      initial_history.cols() != problem_.num_delays() + 1)
    throw std::invalid_argument("initial history must be n x (k+1)");
}

// Forgets every earlier solve and rolls the initial controls out; false (summary says why) if
// that rollout is not finite.
bool SolverCore::Start(const Matrix& initial_history, const Matrix& initial_controls,
                       SolveSummary& summary) {
  std::vector<IterationRecord> records = std::move(summary.history);
  records.clear();  // keeps its capacity
  summary = SolveSummary();
  summary.history = std::move(records);
  policy_matches_ = false;
  gradient_current_ = false;
  euler_current_ = false;
  gradient_at_rounding_ = false;
  policy_mu_ = 0;
  policy_condition_ = -1;
  policy_gauss_newton_ = false;
  // All three trajectories carry the history: they swap roles on every accepted step (and the
  // line search's two with each other on every kept doubling).
  nominal_.SetHistory(initial_history);
  line_search_.SetHistory(initial_history);
  nominal_.controls = initial_controls;
  summary.clipped_initial_controls = problem_.control_bounds.Clip(nominal_.controls);
  backward_->Reset();
  if (!RolloutOpenLoop(problem_, nominal_, rollout_ws_)) {
    summary.status = SolverStatus::kNoFiniteSolution;
    summary.reason = TerminationReason::kNonFiniteInitialRollout;
    return false;
  }
  summary.initial_cost = summary.final_cost = nominal_.cost;
  return true;
}

// Backward pass, stopping tests, step: the termination if the iteration ends the solve.
std::optional<SolverCore::Termination> SolverCore::Iterate(IterationRecord& record,
                                                           bool& policy_current) {
  TerminationReason failure{};
  auto phase = Clock::now();
  const bool backward_ok = BackwardPassWithRestarts(record, failure);
  record.backward_s = Seconds(phase);
  if (!backward_ok) return Termination{SolverStatus::kStalled, failure};
  policy_current = true;
  // A test that held where the gradient is not small: the line search still gets its chance
  // (the model's step can be tiny and yet lower J and the gradient), and ends the solve if it
  // finds nothing.
  std::optional<Termination> unsettled = StopBeforeStep(record);
  if (unsettled && unsettled->reason != TerminationReason::kNotStationary) return unsettled;

  phase = Clock::now();
  const bool accepted = line_search_.Run(nominal_, policy_, expected_, rollout_ws_, record);
  record.line_search_s = Seconds(phase);
  if (!accepted) return unsettled ? SettleWithoutStep(*unsettled) : RejectStep(record);
  policy_current = false;
  return AcceptStep(record);
}

// The tests on the new policy's step, before any rollout: records its norm and the full step's
// predicted reduction.
std::optional<SolverCore::Termination> SolverCore::StopBeforeStep(IterationRecord& record) {
  record.step_norm = StepNorm();
  record.expected_reduction = expected_.At(1.0);
  if (record.step_norm <= options_.step_tolerance) return Converged(TerminationReason::kStepSize);
  if (std::abs(record.expected_reduction) <= options_.cost_tolerance * std::abs(nominal_.cost) &&
      KktSettled(record.expected_reduction)) {
    // Even the full step predicts a change below rounding: a line search would only compare
    // noise (seen on the CSTR: predicted 1e-19, measured 4e-16).
    return Converged(TerminationReason::kCostChange);
  }
  return std::nullopt;
}

// The accepted step becomes the nominal: its Jacobians, a smaller mu, and the test on the
// measured reduction.
std::optional<SolverCore::Termination> SolverCore::AcceptStep(IterationRecord& record) {
  std::swap(nominal_, line_search_.accepted());  // swaps buffers, no copy
  gradient_current_ = false;
  euler_current_ = false;
  record.cost = nominal_.cost;
  const auto phase = Clock::now();
  ComputeJacobians();
  record.derivatives_s = Seconds(phase);
  DecreaseMu();
  // With bounds binding the next pass decides (KktSettled needs the gradient there).
  if (std::abs(record.actual_reduction) <= options_.cost_tolerance * std::abs(nominal_.cost) &&
      !BoundsBind()) {
    // A step that changed J little but left a gradient: the next pass's tests decide.
    if (NominalStationarity() > options_.stationarity_tolerance) return std::nullopt;
    return Converged(TerminationReason::kCostChange);
  }
  return std::nullopt;
}

// No step length was accepted: a larger mu, unless it cannot grow.
std::optional<SolverCore::Termination> SolverCore::RejectStep(IterationRecord& record) {
  if (!Regularized())
    return Termination{SolverStatus::kStalled, TerminationReason::kLineSearchFailed};
  IncreaseMu();
  if (mu_ > options_.regularization.max) {
    record.mu = mu_;
    return Termination{SolverStatus::kStalled, TerminationReason::kRegularizationLimit};
  }
  return std::nullopt;
}

// The returned policy must belong to the returned trajectory; then the summary's totals.
void SolverCore::Finish(bool policy_current, SolveSummary& summary) {
  RecomputeFinalPolicy(policy_current);
  summary.policy_regularization = policy_mu_;
  summary.diagnostics.q_uu_condition = policy_condition_ < 0 ? 0 : policy_condition_;
  const SolveDiagnostics& euler = NominalEulerSteps();
  summary.diagnostics.unstable_steps = euler.unstable_steps;
  summary.diagnostics.first_unstable_step = euler.first_unstable_step;
  summary.diagnostics.worst_step_growth = euler.worst_step_growth;
  summary.diagnostics.worst_step_factor = euler.worst_step_factor;
  summary.stationarity = NominalStationarity();
  summary.diagnostics.gradient_at_rounding = gradient_at_rounding_;
  summary.final_cost = nominal_.cost;
  summary.active_bounds = problem_.control_bounds.CountActive(nominal_.controls);
  summary.gauss_newton_fallback = GaussNewtonFallbackInEffect();
  summary.gauss_newton_passes = gauss_newton_passes_;
  summary.kkt_residual = summary.stationarity;
}

// The written policy at mu = 0 where Q_uu is positive definite there (the exact gains of the
// quadratic model, not those of the last pass's regularisation), else at the smallest mu from
// the current one on that works; policy_mu_ says which.
void SolverCore::RecomputeFinalPolicy(bool policy_current) {
  if (policy_current && policy_mu_ == 0 && !policy_gauss_newton_ && policy_condition_ >= 0) {
    policy_matches_ = true;
    return;
  }
  const BackwardPassSettings exact{options_.method, options_.regularization.type, 0.0};
  if (RunBackwardPass(exact, true)) {
    policy_matches_ = true;
    return;
  }
  IterationRecord scratch_record;
  TerminationReason failure{};
  // Start within the limits, so that "matches" means a pass at an admissible mu.
  mu_ = Regularized()
            ? std::min(std::max(mu_, options_.regularization.min), options_.regularization.max)
            : 0.0;
  policy_matches_ = BackwardPassWithRestarts(scratch_record, failure, true);
  if (!policy_matches_) policy_condition_ = -1;
}

const char* ToString(SolverStatus s) {
  switch (s) {
    case SolverStatus::kConverged:
      return "converged";
    case SolverStatus::kIterationLimit:
      return "iteration_limit";
    case SolverStatus::kStalled:
      return "stalled";
    case SolverStatus::kStopped:
      return "stopped";
    case SolverStatus::kNoFiniteSolution:
      return "no_finite_solution";
    case SolverStatus::kInfeasible:
      return "infeasible";
    case SolverStatus::kTimeLimit:
      return "time_limit";
  }
  return "?";
}

const char* ToString(TerminationReason r) {
  switch (r) {
    case TerminationReason::kCostChange:
      return "cost_change";
    case TerminationReason::kStepSize:
      return "step_size";
    case TerminationReason::kMaxIterations:
      return "max_iterations";
    case TerminationReason::kRegularizationLimit:
      return "regularization_limit";
    case TerminationReason::kLineSearchFailed:
      return "line_search_failed";
    case TerminationReason::kNotPositiveDefinite:
      return "q_uu_not_positive_definite";
    case TerminationReason::kNonFiniteInitialRollout:
      return "non_finite_initial_rollout";
    case TerminationReason::kCallbackStop:
      return "stopped_by_callback";
    case TerminationReason::kNotStationary:
      return "not_stationary";
    case TerminationReason::kRestartLimit:
      return "restart_limit";
    case TerminationReason::kUnstableStep:
      return "unstable_step";
    case TerminationReason::kConstraintViolation:
      return "constraint_violation";
    case TerminationReason::kTimeLimit:
      return "time_limit";
  }
  return "?";
}

std::string SolveSummary::Message() const {
  std::ostringstream out;
  out << ToString(status) << " (" << ToString(reason) << ") after " << iterations << " iterations";
  switch (reason) {
    case TerminationReason::kCostChange:
      out << ": relative cost change below tolerance";
      break;
    case TerminationReason::kStepSize:
      out << ": feed-forward step below tolerance";
      break;
    case TerminationReason::kMaxIterations:
      out << ": iteration limit reached";
      break;
    case TerminationReason::kRegularizationLimit:
      out << ": regularisation exceeded its maximum";
      break;
    case TerminationReason::kLineSearchFailed:
      out << ": no step length reduced the cost";
      break;
    case TerminationReason::kNotPositiveDefinite:
      out << ": Q_uu not positive definite (no regularisation)";
      break;
    case TerminationReason::kNonFiniteInitialRollout:
      out << ": the initial rollout is not finite";
      break;
    case TerminationReason::kCallbackStop:
      out << ": the iteration callback asked to stop";
      break;
    case TerminationReason::kNotStationary:
      out << ": the cost stopped changing, but the gradient of J is not small (stationarity "
          << stationarity << ")";
      break;
    case TerminationReason::kUnstableStep:
      out << ": the convergence tests held, but on a trajectory where an explicit Euler step is "
             "unstable (see the warnings), where no test can certify a local minimum";
      break;
    case TerminationReason::kRestartLimit:
      out << ": the backward pass failed " << RegularizationOptions::kMaxRestarts + 1
          << " times in one iteration";
      break;
    case TerminationReason::kTimeLimit:
      out << ": the time limit of " << time_limit_s << " s was reached";
      break;
    case TerminationReason::kConstraintViolation: {
      const char* outer = outer_iterations == 1 ? " outer iteration" : " outer iterations";
      if (status == SolverStatus::kInfeasible)
        out << ": a hard constraint is still violated by " << constraint_violation << " after "
            << outer_iterations << outer;
      else  // the constraints hold, their multipliers did not settle
        out << ": the constraints hold (largest violation " << constraint_violation
            << "), but their multipliers did not settle (complementarity) within "
            << outer_iterations << outer;
      break;
    }
  }
  return out.str();
}

std::vector<std::string> SolveSummary::Warnings() const {
  std::vector<std::string> warnings;
  const SolveDiagnostics& d = diagnostics;
  if (d.unstable_steps > 0) {
    std::ostringstream out;
    out << "unstable explicit Euler step: at " << d.unstable_steps << " step"
        << (d.unstable_steps == 1 ? "" : "s")
        << " of the returned trajectory (first i = " << d.first_unstable_step
        << ") explicit Euler is past its stability limit: it "
        << "amplifies a mode by up to " << d.worst_step_growth
        << " times the exact flow's growth over one step (|dt * eigenvalue of dF/dx| = "
        << d.worst_step_factor
        << "); there J and its gradient change by orders of magnitude with rounding-level changes "
           "of the controls, and describe the discretisation, not the ode (use a smaller dt, "
           "integrator rk4, or for a stiff model integrator implicit_euler)";
    warnings.push_back(out.str());
  }
  if (d.gradient_at_rounding) {
    std::ostringstream out;
    out << "the exact gradient of J is not small (stationarity " << stationarity
        << "), but an unregularised Newton step predicts no decrease: J is so ill-conditioned in "
           "the controls (e.g. an open-loop unstable system over a long horizon) that its "
           "gradient cannot get smaller in double precision; the point is a minimum as far as "
           "the solver can tell";
    warnings.push_back(out.str());
  }
  if (d.q_uu_condition > SolveDiagnostics::kIllConditionedQuu) {
    std::ostringstream out;
    out << "Q_uu is extremely ill-conditioned (condition number " << d.q_uu_condition << " > "
        << SolveDiagnostics::kIllConditionedQuu
        << "): the written feed-forward and gains may have lost most of their digits";
    warnings.push_back(out.str());
  }
  warnings.insert(warnings.end(), model_warnings.begin(), model_warnings.end());
  return warnings;
}

}  // namespace ddpd
