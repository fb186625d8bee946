#include "ddpd/train/pendulum_dataset.hpp"

#include "ddpd/models/pendulum_dynamics.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace ddpd::train {
namespace {
constexpr double kTwoPi = 6.283185307179586;
constexpr uint64_t kSplitStream = 0xFFFFFFFFull;  // above any trajectory index
}  // namespace

std::string PendulumDataOptions::Validate() const {
  std::ostringstream why;
  if (trajectories < 1) why << "trajectories must be >= 1\n";
  if (steps < 1) why << "steps must be >= 1\n";
  if (!(input_bound >= 0) || !std::isfinite(input_bound)) why << "input_bound must be >= 0\n";
  if (!(sinusoid_fraction >= 0 && sinusoid_fraction <= 1)) why << "sinusoid_fraction must be in [0, 1]\n";
  if (!(min_frequency >= 0 && min_frequency <= max_frequency) || !std::isfinite(max_frequency))
    why << "need 0 <= min_frequency <= max_frequency\n";
  if (!(validation_fraction >= 0 && validation_fraction < 1)) why << "validation_fraction must be in [0, 1)\n";
  if (validation_fraction > 0 && trajectories < 2)
    why << "a validation split needs at least 2 trajectories\n";
  return why.str();
}

Vector PendulumRestVisible(const PendulumParameters& p) { return PendulumObservation(p, 0.0); }

Matrix PendulumInputs(const PendulumDataOptions& o, const PendulumParameters& p, int index) {
  UniformStream random(o.seed, static_cast<uint64_t>(index));
  Matrix u(1, o.steps);
  const bool sinusoid = random.Next() < o.sinusoid_fraction;
  const double amplitude = random.Next(0.0, o.input_bound);
  if (sinusoid) {
    const double frequency = random.Next(o.min_frequency, o.max_frequency);
    const double phase = random.Next(0.0, kTwoPi);
    for (int i = 0; i < o.steps; ++i) u(0, i) = amplitude * std::sin(kTwoPi * frequency * i * p.dt + phase);
  } else {
    for (int i = 0; i < o.steps; ++i) u(0, i) = random.Next(-amplitude, amplitude);
  }
  return u;
}

Matrix SimulatePendulumAngles(const PendulumParameters& p, const Matrix& controls) {
  Eigen::Vector2d x = Eigen::Vector2d::Zero();
  Matrix angles(1, controls.cols());
  for (Eigen::Index i = 0; i < controls.cols(); ++i) {
    x = PendulumStep(p, x, controls(0, i));
    angles(0, i) = x[0];
  }
  return angles;
}

Matrix PendulumVisible(const PendulumParameters& p, const Matrix& angles) {
  Matrix visible(2, angles.cols());
  for (Eigen::Index i = 0; i < angles.cols(); ++i) visible.col(i) = PendulumObservation(p, angles(0, i));
  return visible;
}

PendulumDataset GeneratePendulumDataset(const PendulumParameters& p, const PendulumDataOptions& o) {
  if (const std::string why = o.Validate(); !why.empty()) throw std::invalid_argument(why);
  if (const std::string why = ValidatePendulumParameters(p); !why.empty())
    throw std::invalid_argument("pendulum parameters out of range: " + why);
  const int count = o.trajectories, T = o.steps;
  SequenceDataset all;
  all.initial_visible = PendulumRestVisible(p);
  all.inputs.assign(T, Matrix(1, count));
  all.targets.assign(T, Matrix(2, count));
  for (int t = 0; t < count; ++t) {
    const Matrix u = PendulumInputs(o, p, t);
    const Matrix y = PendulumVisible(p, SimulatePendulumAngles(p, u));
    for (int i = 0; i < T; ++i) {
      all.inputs[i](0, t) = u(0, i);
      all.targets[i].col(t) = y.col(i);
    }
  }
  // Seeded permutation; its first trajectories are the validation set.
  std::vector<int> order(count);
  for (int t = 0; t < count; ++t) order[t] = t;
  UniformStream shuffle(o.seed, kSplitStream);
  for (int i = count - 1; i > 0; --i) std::swap(order[i], order[shuffle.Below(static_cast<uint64_t>(i) + 1)]);
  int validation = static_cast<int>(std::floor(o.validation_fraction * count));
  if (o.validation_fraction > 0 && validation < 1) validation = 1;
  if (validation >= count) validation = count - 1;
  PendulumDataset data;
  data.validation_ids.assign(order.begin(), order.begin() + validation);
  data.train_ids.assign(order.begin() + validation, order.end());
  data.train = all.Subset(data.train_ids);
  data.validation = all.Subset(data.validation_ids);
  return data;
}

}  // namespace ddpd::train
