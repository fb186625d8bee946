// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// What a network trained on a plant sees of it, as a training config's `observation:` section
// gives it and a weights file records it:
//   kind "pendulum"           the pendulum's positions, scale (sin theta, -cos theta)
//                             (config type: pendulum_positions)
//   kind "cartpole_positions" the cart-pole's cart and pole-tip positions
//   kind "state"              the plant's whole state (plants without a built-in map)
//   kind "expressions"        expressions of the plant's state (plants/expression_observation.hpp)
// A built-in kind is the plant type's own ObservedPlant::PlantObservation(); its parameters
// (scales) are the plant's.

#include <memory>
#include <string>
#include <vector>

#include "ddpd/config/registry/model_registry.hpp"
#include "ddpd/plants/observation.hpp"

namespace ddpd::io {

struct ObservationChoice {
  std::string kind;                      // as recorded in a weights file (above)
  std::vector<std::string> expressions;  // kind "expressions"
};

// The state names expressions may use on plant: its type's (ModelSpec::StateNames), else
// x1..xn.
std::vector<std::string> PlantStateNames(const ModelConfig& plant);

// The plant's at-rest window (n x (k+1)), or why it has none.
std::string PlantRestHistory(const ModelConfig& plant, Matrix& history);

// The observation of plant chosen by choice. Throws std::invalid_argument (the kind does not fit
// the plant, or the plant has no rest state) or expr::ExpressionError (an expression is wrong).
std::shared_ptr<const Observation> BuildObservation(const ModelConfig& plant,
                                                    const ObservationChoice& choice);

// The plant's own kind: its built-in map if it has one ("pendulum", "cartpole_positions"), else
// "state".
std::string DefaultObservationKind(const ModelConfig& plant);

// A model section as ToJson(ModelConfig) wrote it, read back through the registry (as a
// weights file records the plant). Issues go to log with keys under key_prefix.
ModelSizesKnown ReadRecordedModel(const nlohmann::json& recorded, ModelConfig& model, IssueLog& log,
                                  const std::string& key_prefix);

}  // namespace ddpd::io
