// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/config/registry/model_capabilities.hpp"

#include <vector>

#include "ddpd/config/registry/model_registry.hpp"

namespace ddpd::io {

std::string RestHistory(const ModelConfig& model, Matrix& history) {
  if (const auto* rest = model.As<HasRestWindow>()) return rest->RestHistory(model, history);
  std::vector<std::string> with_rest;
  for (const ModelTypeEntry* entry : ModelTypes())
    if (entry->has_rest_history) with_rest.push_back(entry->name);
  std::string list;
  for (size_t i = 0; i < with_rest.size(); ++i)
    list += (i == 0 ? "" : i + 1 == with_rest.size() ? " and " : ", ") + with_rest[i];
  return "at_rest is defined for model types " + list + " only; give n numbers";
}

bool RestIsDefaultHistory(const ModelConfig& model) {
  const auto* rest = model.As<HasRestWindow>();
  return rest && rest->RestIsDefaultHistory();
}

std::shared_ptr<const Observation> BuiltinObservation(const ModelConfig& model) {
  const auto* observed = model.As<ObservedPlant>();
  return observed ? observed->PlantObservation() : nullptr;
}

std::shared_ptr<const ModelConfig> RecordedPlant(const ModelConfig& model) {
  const auto* network = model.As<RecordedNetworkPlant>();
  return network ? network->RecordedPlant() : nullptr;
}

std::shared_ptr<const Observation> VisibleObservation(const ModelConfig& model) {
  const auto* network = model.As<RecordedNetworkPlant>();
  return network ? network->VisibleObservation() : nullptr;
}

AngleSource DefaultAngleSource(const ModelConfig& model) {
  const auto* rules = model.As<AngleSourceRules>();
  return rules ? rules->DefaultAngleSource() : AngleSource::kState;
}

std::string AngleSourceIssue(const ModelConfig& model, AngleSource source) {
  if (const auto* rules = model.As<AngleSourceRules>())
    return rules->AngleSourceIssue(model, source);
  return StateCountAngleSourceIssue(model, source);
}

std::string StateCountAngleSourceIssue(const ModelConfig& model, AngleSource source) {
  if (source == AngleSource::kVisible && model.state_dim < 2)
    return "the angle from visible coordinates needs n >= 2 states, the model has " +
           std::to_string(model.state_dim);
  return "";
}

}  // namespace ddpd::io
