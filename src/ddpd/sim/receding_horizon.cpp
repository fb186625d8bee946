// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/sim/receding_horizon.hpp"

#include <time.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>

#include "ddpd/core/parallel_for.hpp"
#include "ddpd/sim/network_observer.hpp"
#include "ddpd/sim/normal_stream.hpp"
#include "ddpd/sim/time_origin.hpp"
#include "ddpd/solver/feedback_law.hpp"
#include "ddpd/solver/rollout.hpp"
#include "ddpd/solver/solver.hpp"

namespace ddpd {

void ShiftWarmStart(const Matrix& previous, int elapsed, MatrixRef warm) {
  const Eigen::Index last = previous.cols() - 1;
  // Ascending c reads columns >= c: safe in place (previous and warm the same matrix).
  for (Eigen::Index c = 0; c < warm.cols(); ++c)
    warm.col(c) = previous.col(std::min<Eigen::Index>(c + elapsed, last));
}

bool ClosedLoopWarmStart(const Problem& model, const Trajectory& previous, const Policy& policy,
                         int elapsed, Trajectory& warm, Vector& deviation, Vector& control,
                         ModelScratch* scratch) {
  const int h = static_cast<int>(warm.controls.cols()),
            h_prev = static_cast<int>(previous.controls.cols());
  const int n = model.state_dim(), blocks = model.num_delays() + 1;
  const FeedbackShape shape{n, blocks, n};
  for (int c = 0; c < h; ++c) {
    const int tau = c + elapsed;  // the same time in the previous plan's frame
    if (tau < h_prev) {
      control = previous.controls.col(tau);
      // Block j compares x_{c-j} with xbar_{tau-j}; before the previous plan's start both are
      // the same measured history, so those deviations are zero (skipped, as in the solver).
      const auto dev = [&](int t) -> const Vector& {
        deviation = warm.state(t - elapsed) - previous.state(t);
        return deviation;
      };
      AddFeedback(policy.gains[tau], tau, shape, dev, control);
    } else {
      control = previous.controls.col(h_prev - 1);
    }
    if (model.control_bounds.active())
      control = control.cwiseMax(model.control_bounds.lower).cwiseMin(model.control_bounds.upper);
    warm.controls.col(c) = control;
    model.dynamics->Next(warm.window(c), control, warm.state(c + 1), scratch);
    if (!control.allFinite() || !warm.state(c + 1).allFinite()) return false;
  }
  return true;
}

NonFinitePlanError::NonFinitePlanError(int sample_index, int step_index, Trajectory trajectory)
    : std::runtime_error("mpc: sample " + std::to_string(sample_index) + ", re-solve at step " +
                         std::to_string(step_index) +
                         ": the plan is not finite (a derivative of the model or the cost is "
                         "not finite along it)"),
      sample(sample_index),
      step(step_index),
      plan(std::move(trajectory)) {}

namespace {

bool PlanFinite(const Solver& solver) {
  const Trajectory& x = solver.trajectory();
  const Policy& policy = solver.policy();
  if (!x.states.allFinite() || !x.controls.allFinite() || !policy.feedforward.allFinite())
    return false;
  for (const Matrix& gain : policy.gains)
    if (!gain.allFinite()) return false;
  return true;
}

// CPU seconds of the calling thread (0 where the clock is unavailable).
double ThreadCpuSeconds() {
  timespec t{};
  if (clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t) != 0) return 0.0;
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// One thread's solvers and buffers, sized once and reused for every sample it runs.
class MpcWorker {
 public:
  MpcWorker(const Problem& model, const SolverOptions& solver_options, const Problem& plant,
            const RecedingHorizonOptions& o, const PlantObservation& observation)
      : origin_(std::make_shared<TimeOrigin>()),
        model_(ShiftedInTime(model, origin_)),
        plant_(plant),
        o_(o),
        first_limit_(solver_options.max_iterations),
        plant_traj_(plant),
        plant_ws_(plant) {
    SolverOptions options = solver_options;
    options.max_iterations = std::max(solver_options.max_iterations, o.max_iterations);
    solvers_.resize(o.horizon + 1);
    warm_.resize(o.horizon + 1);
    for (int i = 0; i < o.steps; i += o.resolve_every) {
      const int h = ResolveHorizon(o, i);
      if (solvers_[h]) continue;
      Problem p = model_;  // each re-solve sees the absolute time of its steps
      p.horizon = h;
      solvers_[h] = std::make_unique<Solver>(p, options);
      warm_[h] = Trajectory(p);
    }
    history_ = Matrix::Zero(model.state_dim(), model.num_delays() + 1);
    deviation_ = Vector::Zero(model.state_dim());
    warm_deviation_ = Vector::Zero(model.state_dim());
    warm_control_ = Vector::Zero(model.control_dim());
    warm_scratch_ = model.dynamics->CreateScratch();
    if (observation.observer())
      observer_ = std::make_unique<NetworkObserver>(
          observation.network, observation.map, observation.network_history, o.steps,
          observation.observer_settings, observation.network_time_step);
    // A pointer fits std::function's small buffer: constructing the callback allocates nothing.
    callback_ = [limit = &limit_](const IterationRecord& r) {
      return r.iteration >= *limit ? IterationDecision::kStop : IterationDecision::kContinue;
    };
    summary_.history.reserve(options.max_iterations + 1);
  }

  void Run(int sample, const Matrix& initial_controls, MpcSampleOutcome& out, Matrix* first_plan) {
    const int n = plant_.state_dim(), m = plant_.control_dim(), steps = o_.steps;
    const int k_model = model_.num_delays(), k_plant = plant_.num_delays();
    const double step_std = o_.noise_sigma * std::sqrt(plant_.time_step);
    NormalStream noise(o_.seed, static_cast<uint64_t>(sample));
    SampleOutcome& run = out.run;
    run.states.resize(n, steps + 1);
    run.controls.setZero(m, steps);
    run.diverged = false;
    run.steps_completed = 0;
    out.resolves.clear();
    out.non_finite_step = -1;
    out.resolves.reserve(static_cast<size_t>((steps + o_.resolve_every - 1) / o_.resolve_every));
    plant_traj_.SetHistory(plant_.initial_history);
    if (observer_) observer_->Reset(plant_traj_.state(0));
    const Solver* plan = nullptr;      // the last plan, or null when its re-solve failed
    const Matrix* fallback = nullptr;  // then: its warm start, applied open loop
    int plan_start = 0;
    const Trajectory& measured = plant_traj_;
    const auto deviation = [&](int t) -> const Vector& {
      if (observer_)
        deviation_ = observer_->state(plan_start + t) - plan->trajectory().state(t);
      else
        deviation_ = measured.state(plan_start + t) - plan->trajectory().state(t);
      return deviation_;
    };
    const FeedbackShape shape{model_.state_dim(), k_model + 1, model_.state_dim()};
    Vector& u = plant_ws_.control;
    for (int i = 0; i < steps; ++i) {
      if (i % o_.resolve_every == 0) {
        const int h = ResolveHorizon(o_, i);
        Solver& solver = *solvers_[h];
        for (int j = 0; j <= k_model; ++j) {
          if (observer_)
            history_.col(j) = observer_->state(i - j);
          else
            history_.col(j) = plant_traj_.state(std::max(i - j, -k_plant));
        }
        Trajectory& warm_traj = warm_[h];
        Matrix& warm = warm_traj.controls;
        origin_->step = i;  // the warm start's rollout and the re-solve start at t = i dt
        if (i == 0) {
          ShiftWarmStart(initial_controls, 0, warm);
        } else if (plan) {
          warm_traj.SetHistory(history_);
          if (!ClosedLoopWarmStart(model_, plan->trajectory(), plan->policy(), i - plan_start,
                                   warm_traj, warm_deviation_, warm_control_, warm_scratch_.get()))
            ShiftWarmStart(plan->trajectory().controls, i - plan_start, warm);
        } else {
          ShiftWarmStart(*fallback, i - plan_start, warm);
        }
        limit_ = i == 0 ? first_limit_ : o_.max_iterations;
        const double cpu_start = ThreadCpuSeconds();
        solver.Solve(history_, warm, summary_, callback_);
        const double cpu = ThreadCpuSeconds() - cpu_start;
        ResolveRecord record;
        record.step = i;
        record.horizon = h;
        record.solve_time_s = summary_.solve_time_s;
        record.solve_cpu_s = cpu;
        record.iterations = summary_.iterations;
        record.status = summary_.status == SolverStatus::kStopped ? SolverStatus::kIterationLimit
                                                                  : summary_.status;
        record.predicted_cost =
            summary_.status == SolverStatus::kNoFiniteSolution ? 0.0 : summary_.final_cost;
        out.resolves.push_back(record);
        plan_start = i;
        if (summary_.status != SolverStatus::kNoFiniteSolution && !PlanFinite(solver)) {
          // No policy to apply (never written): RunRecedingHorizon reports it.
          out.non_finite_step = i;
          out.non_finite_plan = solver.trajectory();
          return;
        }
        if (summary_.status == SolverStatus::kNoFiniteSolution) {
          plan = nullptr;
          fallback = &warm;
        } else {
          plan = &solver;
          fallback = nullptr;
          if (i == 0 && first_plan) *first_plan = solver.trajectory().states.rightCols(h + 1);
        }
      }
      const int c = i - plan_start;
      if (plan && c < plan->trajectory().controls.cols()) {
        u = plan->trajectory().controls.col(c);
        AddFeedback(plan->policy().gains[c], c, shape, deviation, u);
      } else {
        const Matrix& held = plan ? plan->trajectory().controls : *fallback;
        u = held.col(std::min<Eigen::Index>(c, held.cols() - 1));
      }
      if (model_.control_bounds.active())
        u = u.cwiseMax(model_.control_bounds.lower).cwiseMin(model_.control_bounds.upper);
      plant_traj_.controls.col(i) = u;
      plant_.dynamics->Next(plant_traj_.window(i), u, plant_traj_.state(i + 1),
                            plant_ws_.scratch.get());
      if (step_std > 0)
        // Not on carried past controls (dead time): the plant applied exactly those.
        for (int r = 0; r < plant_.dynamics->model_state_dim(); ++r)
          plant_traj_.state(i + 1)[r] += step_std * noise.Next();
      run.steps_completed = i + 1;
      if (!u.allFinite() || !plant_traj_.state(i + 1).allFinite() ||
          plant_traj_.state(i + 1).lpNorm<Eigen::Infinity>() > o_.divergence_bound) {
        run.diverged = true;
        break;
      }
      if (observer_) observer_->Advance(u, plant_traj_.state(i + 1));
    }
    for (int i = 0; i <= run.steps_completed; ++i) run.states.col(i) = plant_traj_.state(i);
    run.controls.leftCols(run.steps_completed) = plant_traj_.controls.leftCols(run.steps_completed);
    run.cost = run.diverged ? 0.0 : TrajectoryCost(plant_, plant_traj_, plant_ws_);
    if (!std::isfinite(run.cost)) run.diverged = true, run.cost = 0.0;
  }

 private:
  std::shared_ptr<TimeOrigin> origin_;  // the step of the re-solve under way
  Problem model_;                       // the model and its costs seen from origin_
  const Problem& plant_;
  const RecedingHorizonOptions& o_;
  int first_limit_;
  int limit_ = 0;
  std::vector<std::unique_ptr<Solver>> solvers_;  // by horizon length; null where none is needed
  std::vector<Trajectory> warm_;                  // the warm start for each solver
  Matrix history_;
  Vector deviation_, warm_deviation_, warm_control_;
  std::unique_ptr<ModelScratch> warm_scratch_;
  SolveSummary summary_;
  IterationCallback callback_;
  Trajectory plant_traj_;
  RolloutWorkspace plant_ws_;
  std::unique_ptr<NetworkObserver> observer_;
};

std::string CheckFit(const Problem& model, const Matrix& initial_controls, const Problem& plant,
                     const RecedingHorizonOptions& o, const PlantObservation& observation) {
  if (std::string why = model.Validate(); !why.empty()) return "model: " + why;
  if (std::string why = plant.Validate(); !why.empty()) return "plant: " + why;
  if (o.steps < 1 || o.horizon < 1 || o.resolve_every < 1 || o.max_iterations < 0 || o.samples < 1)
    return "steps, horizon, resolve_every, samples must be >= 1 and max_iterations >= 0";
  if (!o.shrinking && o.resolve_every > o.horizon) return "resolve_every must be <= horizon";
  if (plant.horizon != o.steps) return "the plant's horizon must be the number of steps";
  if (model.control_dim() != plant.control_dim()) return "the model and the plant have different m";
  if (initial_controls.rows() != model.control_dim() || initial_controls.cols() < 1)
    return "initial controls must be m x N";
  if (observation.observer()) {
    if (observation.map->plant_state_dim() != plant.state_dim())
      return "the observation is not of the plant";
    if (observation.network->state_dim() != model.state_dim())
      return "the observer's network is not the model";
  } else if (model.state_dim() != plant.state_dim()) {
    return "the model's n differs from the plant's and there is no observer";
  }
  return "";
}

}  // namespace

RecedingHorizonResult RunRecedingHorizon(const Problem& model, const SolverOptions& solver_options,
                                         const Matrix& initial_controls, const Problem& plant,
                                         const RecedingHorizonOptions& options,
                                         const PlantObservation& observation,
                                         const std::function<void(int done)>& progress) {
  if (const std::string why = CheckFit(model, initial_controls, plant, options, observation);
      !why.empty())
    throw std::invalid_argument("mpc: " + why);
  if (const std::string why = solver_options.Validate(); !why.empty())
    throw std::invalid_argument(why);
  RecedingHorizonResult result;
  result.samples.resize(options.samples);
  std::mutex mutex;  // guards done and progress
  int done = 0;
  ParallelFor(options.samples, WorkerCount(options.threads, options.samples), [&](int) {
    return [&, w = MpcWorker(model, solver_options, plant, options, observation)](int s) mutable {
      w.Run(s, initial_controls, result.samples[s], s == 0 ? &result.first_plan_states : nullptr);
      const std::lock_guard<std::mutex> lock(mutex);
      ++done;
      if (progress) progress(done);
    };
  });
  for (size_t s = 0; s < result.samples.size(); ++s)
    if (MpcSampleOutcome& sample = result.samples[s]; sample.non_finite_step >= 0)
      throw NonFinitePlanError(static_cast<int>(s), sample.non_finite_step,
                               std::move(sample.non_finite_plan));
  return result;
}

}  // namespace ddpd
