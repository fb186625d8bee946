// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/sim/monte_carlo.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "ddpd/core/parallel_for.hpp"
#include "ddpd/sim/network_observer.hpp"
#include "ddpd/sim/normal_stream.hpp"
#include "ddpd/solver/feedback_law.hpp"
#include "ddpd/solver/rollout.hpp"

namespace ddpd {
namespace {

// Per-thread buffers for the controller's view of the plant.
struct ControllerWorkspace {
  ControllerWorkspace(int dim, const PlantObservation& observation, int steps)
      : observed(dim),
        deviation(dim),
        map_scratch(observation.map ? observation.map->CreateScratch() : nullptr) {
    if (observation.observer())
      observer = std::make_unique<NetworkObserver>(
          observation.network, observation.map, observation.network_history, steps,
          observation.observer_settings, observation.network_time_step);
  }
  Vector observed, deviation;
  std::unique_ptr<NetworkObserver> observer;  // simulation.observer: network or kalman
  std::unique_ptr<ObservationScratch> map_scratch;
};

void RunSample(const Problem& plant, const ClosedLoopPolicy& policy,
               const SimulationOptions& options, const PlantObservation& observation, int sample,
               Trajectory& traj, RolloutWorkspace& ws, ControllerWorkspace& cw,
               SampleOutcome& out) {
  const int n = plant.state_dim(), N = plant.horizon;
  NetworkObserver* observer = cw.observer.get();
  const int seen = observer ? policy.state_dim() : observation.map ? observation.dim() : n;
  const FeedbackShape shape{policy.state_dim(), policy.num_blocks(), seen};
  const auto deviation = [&](int t) -> const Vector& {
    if (observer) {
      cw.deviation = observer->state(t) - policy.nominal_states.col(t);
    } else if (observation.map) {
      observation.map->Map(traj.state(t), cw.observed, cw.map_scratch.get());
      cw.deviation = cw.observed - policy.nominal_states.col(t).head(seen);
    } else {
      cw.deviation = traj.state(t) - policy.nominal_states.col(t);
    }
    return cw.deviation;
  };
  const double step_std = options.noise_sigma * std::sqrt(plant.time_step);
  NormalStream noise(options.seed, static_cast<uint64_t>(sample));
  out.states.resize(n, N + 1);
  out.controls.setZero(plant.control_dim(), N);
  out.diverged = false;
  out.steps_completed = 0;
  if (observer) observer->Reset(traj.state(0));
  for (int i = 0; i < N; ++i) {
    ws.control = policy.nominal_controls.col(i);
    AddFeedback(policy.gains[i], i, shape, deviation, ws.control);
    if (options.saturation.active())
      ws.control = ws.control.cwiseMax(options.saturation.lower).cwiseMin(options.saturation.upper);
    traj.controls.col(i) = ws.control;
    plant.dynamics->Next(traj.window(i), ws.control, traj.state(i + 1), ws.scratch.get());
    if (step_std > 0)
      // Not on carried past controls (dead time): the plant applied exactly those.
      for (int r = 0; r < plant.dynamics->model_state_dim(); ++r)
        traj.state(i + 1)[r] += step_std * noise.Next();
    out.steps_completed = i + 1;
    if (!ws.control.allFinite() || !traj.state(i + 1).allFinite() ||
        traj.state(i + 1).lpNorm<Eigen::Infinity>() > options.divergence_bound) {
      out.diverged = true;
      break;
    }
    if (observer) observer->Advance(ws.control, traj.state(i + 1));
  }
  for (int i = 0; i <= out.steps_completed; ++i) out.states.col(i) = traj.state(i);
  out.controls.leftCols(out.steps_completed) = traj.controls.leftCols(out.steps_completed);
  out.cost = out.diverged ? 0.0 : TrajectoryCost(plant, traj, ws);
  if (!std::isfinite(out.cost)) out.diverged = true, out.cost = 0.0;
}

}  // namespace

std::vector<SampleOutcome> SimulatePolicy(const Problem& plant, const ClosedLoopPolicy& policy,
                                          const SimulationOptions& options,
                                          const PlantObservation& observation) {
  if (const std::string why = plant.Validate(); !why.empty()) throw std::invalid_argument(why);
  if (const std::string why = CheckPolicyFitsPlant(plant, policy, observation); !why.empty())
    throw std::invalid_argument("policy does not fit the plant: " + why);
  if (options.samples < 1) throw std::invalid_argument("samples must be >= 1");

  std::vector<SampleOutcome> outcomes(options.samples);
  const int dim = observation.observer() ? policy.state_dim()
                  : observation.map      ? observation.dim()
                                         : plant.state_dim();
  ParallelFor(options.samples, WorkerCount(options.threads, options.samples), [&](int) {
    return [&, traj = Trajectory(plant), ws = RolloutWorkspace(plant),
            cw = ControllerWorkspace(dim, observation, plant.horizon)](int s) mutable {
      RunSample(plant, policy, options, observation, s, traj, ws, cw, outcomes[s]);
    };
  });
  return outcomes;
}

StateStatistics ComputeStatistics(const std::vector<SampleOutcome>& samples) {
  StateStatistics stats;
  if (samples.empty()) return stats;
  const Eigen::Index n = samples[0].states.rows(), steps = samples[0].states.cols();
  stats.mean.setZero(n, steps);
  stats.std_dev.setZero(n, steps);
  stats.std_error.setZero(n, steps);
  // Sum deviations from a reference sample: identical samples (the given x_0) then have
  // exactly their value as mean and exactly zero spread, and large offsets lose no digits.
  const SampleOutcome* reference = nullptr;
  for (const auto& s : samples)
    if (!s.diverged) {
      if (!reference) reference = &s;
      stats.mean += s.states - reference->states;
      ++stats.count;
    }
  if (stats.count == 0) return stats;
  stats.mean = reference->states + stats.mean / stats.count;
  for (const auto& s : samples)
    if (!s.diverged) stats.std_dev += (s.states - stats.mean).cwiseAbs2();
  // Sample standard deviation (n - 1); with one sample there is no spread to estimate.
  stats.std_dev = stats.count > 1 ? (stats.std_dev / (stats.count - 1)).cwiseSqrt().eval()
                                  : Matrix::Zero(n, steps);
  stats.std_error = stats.std_dev / std::sqrt(static_cast<double>(stats.count));
  return stats;
}

double Percentile(std::vector<double> values, double p) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const double position = p / 100.0 * static_cast<double>(values.size() - 1);
  const size_t below = static_cast<size_t>(std::floor(position));
  const size_t above = std::min(below + 1, values.size() - 1);
  return values[below] + (position - below) * (values[above] - values[below]);
}

}  // namespace ddpd
