// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/train/sequence_data.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace ddpd::train {
namespace {
constexpr double kTwoPi = 6.283185307179586;
constexpr uint64_t kSplitStream = 0xFFFFFFFFull;  // above any trajectory index
}  // namespace

std::string ExcitationOptions::Validate(int control_dim) const {
  std::ostringstream why;
  if (static_cast<int>(input_bound.size()) != control_dim)
    why << "input_bound must have one entry per control (" << control_dim << ")\n";
  for (double bound : input_bound)
    if (!(bound >= 0) || !std::isfinite(bound)) why << "input_bound must be >= 0\n";
  if (!(sinusoid_fraction >= 0 && sinusoid_fraction <= 1))
    why << "sinusoid_fraction must be in [0, 1]\n";
  if (!(min_frequency >= 0 && min_frequency <= max_frequency) || !std::isfinite(max_frequency))
    why << "need 0 <= min_frequency <= max_frequency\n";
  return why.str();
}

std::string DataOptions::Validate() const {
  std::ostringstream why;
  if (trajectories < 1) why << "trajectories must be >= 1\n";
  if (steps < 1) why << "steps must be >= 1\n";
  if (!(validation_fraction >= 0 && validation_fraction < 1))
    why << "validation_fraction must be in [0, 1)\n";
  if (validation_fraction > 0 && trajectories < 2)
    why << "a validation split needs at least 2 trajectories\n";
  return why.str();
}

Matrix ExcitationInputs(const ExcitationOptions& e, const DataOptions& d, double dt, int index) {
  UniformStream random(d.seed, static_cast<uint64_t>(index));
  const int m = static_cast<int>(e.input_bound.size());
  Matrix u(m, d.steps);
  for (int c = 0; c < m; ++c) {
    const bool sinusoid = random.Next() < e.sinusoid_fraction;
    const double amplitude = random.Next(0.0, e.input_bound[c]);
    if (sinusoid) {
      const double frequency = random.Next(e.min_frequency, e.max_frequency);
      const double phase = random.Next(0.0, kTwoPi);
      for (int i = 0; i < d.steps; ++i)
        u(c, i) = amplitude * std::sin(kTwoPi * frequency * i * dt + phase);
    } else {
      for (int i = 0; i < d.steps; ++i) u(c, i) = random.Next(-amplitude, amplitude);
    }
  }
  return u;
}

Matrix ObservedRollout(const PlantUnderObservation& plant, const Matrix& controls) {
  const DelayedDynamics& f = *plant.dynamics;
  const int n = f.state_dim(), k = f.num_delays(), T = static_cast<int>(controls.cols());
  // Oldest first, as a trajectory stores states, so that each window is a view.
  Matrix states(n, k + 1 + T);
  for (int j = 0; j <= k; ++j) states.col(k - j) = plant.rest_history.col(j);
  const auto scratch = f.CreateScratch();
  const auto observation_scratch = plant.observation->CreateScratch();
  Matrix observed(plant.observation->dim(), T);
  for (int i = 0; i < T; ++i) {
    const WindowView window(states.col(k + i).data(), n, k, i * plant.dt);
    f.Next(window, controls.col(i), states.col(k + i + 1), scratch.get());
    plant.observation->Map(states.col(k + i + 1), observed.col(i), observation_scratch.get());
  }
  return observed;
}

SplitDataset GenerateSequenceData(const PlantUnderObservation& plant, const ExcitationOptions& e,
                                  const DataOptions& d) {
  const int m = plant.dynamics->control_dim();
  if (const std::string why = e.Validate(m) + d.Validate(); !why.empty())
    throw std::invalid_argument(why);
  if (!(plant.dt > 0)) throw std::invalid_argument("the plant's dt must be > 0\n");
  const int count = d.trajectories, T = d.steps;
  SequenceDataset all;
  all.initial_visible = plant.observation->RestValue();
  all.inputs.assign(T, Matrix(m, count));
  all.targets.assign(T, Matrix(plant.observation->dim(), count));
  for (int t = 0; t < count; ++t) {
    const Matrix u = ExcitationInputs(e, d, plant.dt, t);
    const Matrix y = ObservedRollout(plant, u);
    for (int i = 0; i < T; ++i) {
      all.inputs[i].col(t) = u.col(i);
      all.targets[i].col(t) = y.col(i);
    }
  }
  // Seeded permutation; its first trajectories are the validation set.
  std::vector<int> order(count);
  for (int t = 0; t < count; ++t) order[t] = t;
  UniformStream shuffle(d.seed, kSplitStream);
  for (int i = count - 1; i > 0; --i)
    std::swap(order[i], order[shuffle.Below(static_cast<uint64_t>(i) + 1)]);
  int validation = static_cast<int>(std::floor(d.validation_fraction * count));
  if (d.validation_fraction > 0 && validation < 1) validation = 1;
  if (validation >= count) validation = count - 1;
  SplitDataset data;
  data.validation_ids.assign(order.begin(), order.begin() + validation);
  data.train_ids.assign(order.begin() + validation, order.end());
  data.train = all.Subset(data.train_ids);
  data.validation = all.Subset(data.validation_ids);
  return data;
}

}  // namespace ddpd::train
