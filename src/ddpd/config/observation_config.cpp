// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/config/observation_config.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <stdexcept>

#include "ddpd/plants/expression_observation.hpp"

namespace ddpd::io {

std::vector<std::string> PlantStateNames(const ModelConfig& plant) {
  std::vector<std::string> names =
      plant.spec ? plant.spec->StateNames(plant) : std::vector<std::string>{};
  if (static_cast<int>(names.size()) == plant.state_dim) return names;
  names.clear();
  for (int s = 0; s < plant.state_dim; ++s) names.push_back("x" + std::to_string(s + 1));
  return names;
}

std::string PlantRestHistory(const ModelConfig& plant, Matrix& history) {
  if (!plant.spec) return "the plant was not read";
  return RestHistory(plant, history);
}

std::string DefaultObservationKind(const ModelConfig& plant) {
  const auto builtin = BuiltinObservation(plant);
  return builtin ? builtin->name() : "state";
}

std::shared_ptr<const Observation> BuildObservation(const ModelConfig& plant,
                                                    const ObservationChoice& choice) {
  Matrix rest;
  if (const std::string why = PlantRestHistory(plant, rest); !why.empty())
    throw std::invalid_argument("the " + plant.type +
                                " plant has no rest state to start the data from (" + why + ")");
  if (choice.kind == "state")
    return std::make_shared<IdentityObservation>(plant.state_dim, rest.col(0));
  if (choice.kind == "expressions")
    return std::make_shared<ExpressionObservation>(PlantStateNames(plant), choice.expressions,
                                                   rest.col(0));
  const auto builtin = BuiltinObservation(plant);
  if (!builtin || builtin->name() != choice.kind)
    throw std::invalid_argument(
        "the observation '" + choice.kind + "' is not one of the " + plant.type + " plant's (" +
        (builtin ? builtin->name() + ", " : std::string()) + "state, expressions)");
  return builtin;
}

ModelSizesKnown ReadRecordedModel(const nlohmann::json& recorded, ModelConfig& model, IssueLog& log,
                                  const std::string& key_prefix) {
  if (!recorded.is_object() || !recorded.contains("type") || !recorded.at("type").is_string()) {
    log.Add(YAML::Node(), key_prefix,
            "expected the plant's model section (an object with \"type\")");
    return {};
  }
  // The resolved section also carries derived keys (delay_steps, a network's sizes): only the
  // type's own keys are read back.
  nlohmann::json section = {{"type", recorded.at("type")}};
  for (const ModelTypeEntry* entry : ModelTypes())
    if (recorded.at("type") == entry->name)
      for (const std::string& key : entry->keys)
        if (recorded.contains(key)) section[key] = recorded.at(key);
  const YAML::Node node = YAML::Load(section.dump());
  MapReader reader(log, node, key_prefix);
  const ModelSizesKnown known = ReadModelSection(reader, model);
  reader.Finish();
  return known;
}

}  // namespace ddpd::io
