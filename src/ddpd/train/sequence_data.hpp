// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Training data for a delayed network from any plant: trajectories of the plant from its rest
// window, driven by a random excitation, recorded through an observation (what the network will
// see, e.g. the pendulum's positions only). Two kinds of input, drawn per trajectory and control:
//   sinusoid: u(t) = A sin(2 pi f t + phi), A ~ U(0, bound), f ~ U(f_min, f_max) Hz, phi ~ U(0, 2
//   pi) uniform:  u_i ~ U(-A, A) independently per step, A ~ U(0, bound)
// The amplitude A is itself random so that gentle and violent motions are both present (the
// pendulum swing-up needs the slow regime near upright, which a fixed large amplitude would
// rarely visit).
// Seeded: trajectory t draws from its own stream (for control c = 0..m-1 in turn: the kind, A,
// then f and phi or the m steps), the split from another, so a data set is the same for a seed on
// every platform and trajectory t is the same whatever the number of trajectories.

#include <cstdint>
#include <string>
#include <vector>

#include "ddpd/model/delayed_dynamics.hpp"
#include "ddpd/plants/observation.hpp"
#include "ddpd/train/rnn_trainer.hpp"

namespace ddpd::train {

struct ExcitationOptions {
  std::vector<double> input_bound = {100};  // |u_c| <= bound_c, one per control
  double sinusoid_fraction = 0.5;           // the rest are uniform sequences
  double min_frequency = 0.2;               // Hz
  double max_frequency = 2.0;               // Hz
  // "" when usable for control_dim controls, else what is wrong (one line per problem).
  std::string Validate(int control_dim) const;
};

struct DataOptions {
  int trajectories = 2000;
  int steps = 50;                    // of the plant's dt each
  double validation_fraction = 0.1;  // of the trajectories, at least 1 when > 0
  uint64_t seed = 0;
  std::string Validate() const;
};

// What the data comes from: a plant from its rest window (n x (k+1), newest first), stepped with
// dt, seen through observation.
struct PlantUnderObservation {
  const DelayedDynamics* dynamics = nullptr;
  Matrix rest_history;
  double dt = 0;
  const Observation* observation = nullptr;
};

// The inputs (m x steps) of trajectory `index`.
Matrix ExcitationInputs(const ExcitationOptions& excitation, const DataOptions& data, double dt,
                        int index);

// Observations (dim x T) of the plant from its rest window under controls (m x T), each held for
// one step: column i is h(x_{i+1}).
Matrix ObservedRollout(const PlantUnderObservation& plant, const Matrix& controls);

struct SplitDataset {
  SequenceDataset train, validation;
  std::vector<int> train_ids, validation_ids;  // trajectory indices (for ExcitationInputs)
};

// Throws std::invalid_argument on bad options.
SplitDataset GenerateSequenceData(const PlantUnderObservation& plant,
                                  const ExcitationOptions& excitation, const DataOptions& data);

}  // namespace ddpd::train
