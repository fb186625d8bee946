// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/sim/plant_fit.hpp"

namespace ddpd {

std::shared_ptr<const Observation> PolicyObservationMap(
    int policy_n, int plant_n, const std::shared_ptr<const Observation>& network_map,
    const std::shared_ptr<const Observation>& plant_map) {
  const auto map =
      network_map && network_map->plant_state_dim() == plant_n ? network_map : plant_map;
  if (policy_n != plant_n && map && policy_n >= map->dim()) return map;
  return nullptr;
}

std::string ObserverWithoutObservationIssue(int policy_n, const PlantObservation& observation,
                                            const Problem& plant, const std::string& plant_type) {
  if (observation.map) return "";
  return "expected none: an observer needs a policy solved on a network (n = " +
         std::to_string(policy_n) + ") driving a plant seen through an observation (the " +
         plant_type + " plant has n = " + std::to_string(plant.state_dim()) + ")";
}

std::string ObserverNetworkIssue(int policy_n, const Problem& network,
                                 const std::string& model_at) {
  if (network.state_dim() == policy_n) return "";
  return "expected the config's model to be the policy's network (n = " + std::to_string(policy_n) +
         "), found n = " + std::to_string(network.state_dim()) + " (" + model_at + ")";
}

std::string SaturationIssue(const ControlBounds& bounds, const Problem& plant) {
  if (bounds.lower.size() == plant.control_dim()) return "";
  return "expected bounds for the plant's m = " + std::to_string(plant.control_dim()) + " controls";
}

std::string MpcObservationIssue(const Problem& model, const Problem& plant, const Observation* map,
                                const std::string& plant_type, const std::string& model_at) {
  if (model.state_dim() == plant.state_dim() || (map && map->dim() <= model.state_dim())) return "";
  return "expected a plant with the model's n = " + std::to_string(model.state_dim()) +
         " states (" + model_at +
         ") or one seen through an observation of at most that many coordinates, found a " +
         plant_type + " plant of n = " + std::to_string(plant.state_dim());
}

std::string MpcObserverIssue(const Problem& model, const Problem& plant, bool observer_given) {
  if (!observer_given || model.state_dim() != plant.state_dim()) return "";
  return "expected no observer: the model has the plant's n = " +
         std::to_string(plant.state_dim()) +
         " states and re-solves from the measured window (the observer is for a network model on a "
         "plant "
         "seen through an observation)";
}

std::string MpcControlIssue(const Problem& model, const Problem& plant) {
  if (model.control_dim() == plant.control_dim()) return "";
  return "expected a plant with the model's m = " + std::to_string(model.control_dim()) +
         " controls, found m = " + std::to_string(plant.control_dim());
}

}  // namespace ddpd
