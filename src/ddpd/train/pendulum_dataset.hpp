#pragma once
// The training data of the paper's Section V: 1 s trajectories of the true pendulum at 20 ms
// (50 steps), each from the hanging rest, driven by a random input, recorded as positions only
// (the visible coordinates scale * (sin theta, -cos theta)). Two kinds of input, drawn per
// trajectory:
//   sinusoid: u(t) = A sin(2 pi f t + phi), A ~ U(0, bound), f ~ U(f_min, f_max) Hz, phi ~ U(0, 2 pi)
//   uniform:  u_i ~ U(-A, A) independently per step, A ~ U(0, bound)
// The amplitude A is itself random so that gentle and violent motions are both present: the
// swing-up needs the slow regime near upright, which a fixed large amplitude would rarely visit.
// Seeded: trajectory t uses its own stream, the split another, so a data set is the same for a
// seed on every platform.

#include <cstdint>
#include <string>

#include "ddpd/models/pendulum.hpp"
#include "ddpd/train/rnn_trainer.hpp"

namespace ddpd::train {

struct PendulumDataOptions {
  int trajectories = 2000;
  int steps = 50;                    // of PendulumParameters::dt each
  double input_bound = 100;          // |u| <= bound (an angular acceleration, rad/s^2)
  double sinusoid_fraction = 0.5;    // the rest are uniform sequences
  double min_frequency = 0.2;        // Hz
  double max_frequency = 2.0;        // Hz
  double validation_fraction = 0.1;  // of the trajectories, at least 1 when > 0
  uint64_t seed = 0;
  // "" when usable, else what is wrong (one line per problem).
  std::string Validate() const;
};

// The rest window's visible state: PendulumObservation(theta = 0).
Vector PendulumRestVisible(const PendulumParameters& p);

// The input sequence (1 x steps) of trajectory `index` (the same for a seed and index whatever
// the number of trajectories).
Matrix PendulumInputs(const PendulumDataOptions& options, const PendulumParameters& p, int index);

// Angles theta_1..theta_T (1 x T) of the true pendulum from rest (theta = theta_dot = 0) under
// controls (1 x T), each held for one dt.
Matrix SimulatePendulumAngles(const PendulumParameters& p, const Matrix& controls);

// Visible coordinates (2 x T) of angles (1 x T).
Matrix PendulumVisible(const PendulumParameters& p, const Matrix& angles);

struct PendulumDataset {
  SequenceDataset train, validation;
  std::vector<int> train_ids, validation_ids;  // trajectory indices (for PendulumInputs)
};

// Throws std::invalid_argument on bad options.
PendulumDataset GeneratePendulumDataset(const PendulumParameters& p, const PendulumDataOptions& options);

}  // namespace ddpd::train
