// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// What only some model types have: each is a small interface that a type's ModelSpec also
// derives from when the type has it (ModelSpec itself is what every model has), asked for with
// ModelConfig::As<Interface>(). The functions below give the answer for any model, the one of
// a type without the interface included.

#include <memory>
#include <string>

#include "ddpd/core/window.hpp"
#include "ddpd/models/pendulum_angle_cost.hpp"
#include "ddpd/plants/observation.hpp"

namespace ddpd::io {

struct ModelConfig;

// A window `initial_state: at_rest` stands for (pendulum, cart-pole, a network).
class HasRestWindow {
 public:
  virtual ~HasRestWindow() = default;
  // n x (k+1), or why this model has none after all (a network without an observation).
  virtual std::string RestHistory(const ModelConfig& model, Matrix& history) const = 0;
  // Whether leaving out both initial_state and initial_history means at_rest (the network).
  virtual bool RestIsDefaultHistory() const { return false; }
};

// A plant with a map of its own of what a controller or a network trained on it sees of it
// (pendulum, cart-pole: positions only).
class ObservedPlant {
 public:
  virtual ~ObservedPlant() = default;
  virtual std::shared_ptr<const Observation> PlantObservation() const = 0;
};

// A plant with a pole to hold upright (pendulum, cart-pole): summary.json of ddpd mpc reports
// the final angle from upright.
class UprightPlant {
 public:
  virtual ~UprightPlant() = default;
  // How far the state's pole is from upright, in degrees (0..180).
  virtual double UprightAngleErrorDeg(ConstVectorRef state) const = 0;
};

// A network trained by `ddpd train`: the plant its data came from (simulate's and mpc's default
// plant) and what its visible states are of that plant; either may be null.
class RecordedNetworkPlant {
 public:
  virtual ~RecordedNetworkPlant() = default;
  virtual std::shared_ptr<const ModelConfig> RecordedPlant() const = 0;
  virtual std::shared_ptr<const Observation> VisibleObservation() const = 0;
};

// cost.type pendulum_angle on a model whose states are not plain coordinates (the pendulum's
// angle, a network's observed coordinates): where the angle is read when angle_from is not
// given, and why a given source does not fit.
class AngleSourceRules {
 public:
  virtual ~AngleSourceRules() = default;
  virtual AngleSource DefaultAngleSource() const { return AngleSource::kState; }
  virtual std::string AngleSourceIssue(const ModelConfig& model, AngleSource source) const = 0;
};

// The rest window, or why there is none (also for a type without one, naming the types with one).
std::string RestHistory(const ModelConfig& model, Matrix& history);
bool RestIsDefaultHistory(const ModelConfig& model);
// null: the whole state.
std::shared_ptr<const Observation> BuiltinObservation(const ModelConfig& model);
// null when the model is not a recorded network or records none.
std::shared_ptr<const ModelConfig> RecordedPlant(const ModelConfig& model);
std::shared_ptr<const Observation> VisibleObservation(const ModelConfig& model);
AngleSource DefaultAngleSource(const ModelConfig& model);
// "" if source fits the model.
std::string AngleSourceIssue(const ModelConfig& model, AngleSource source);
// The rule for every model: visible coordinates need n >= 2 states.
std::string StateCountAngleSourceIssue(const ModelConfig& model, AngleSource source);

}  // namespace ddpd::io
