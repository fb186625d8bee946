// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Whether the plant of `ddpd simulate` or `ddpd mpc` fits what drives it: the policy (and the
// network it was solved on) or the re-solved model. Each rule returns "" when it holds, else
// the message "expected ..., found ..." of the config issue; the command puts it at the key at
// fault. The policy file's own shapes are PolicyFitIssues (sim/closed_loop_policy.hpp).
//
// plant_type names the plant in messages ("pendulum"); model_at says where the model is given
// ("model at file:line:column").

#include <memory>
#include <string>

#include "ddpd/model/control_bounds.hpp"
#include "ddpd/model/problem.hpp"
#include "ddpd/plants/observation.hpp"
#include "ddpd/sim/closed_loop_policy.hpp"

namespace ddpd {

// simulate: the map a policy of policy_n states sees a plant of plant_n states through, or
// null (the whole state). The network's own map (the one its training data went through) is
// preferred when it is of this plant; a map is used only when the sizes differ and the policy
// has at least its coordinates.
std::shared_ptr<const Observation> PolicyObservationMap(
    int policy_n, int plant_n, const std::shared_ptr<const Observation>& network_map,
    const std::shared_ptr<const Observation>& plant_map);

// simulate with an observer: it needs a map (a policy on a network driving an observed plant).
std::string ObserverWithoutObservationIssue(int policy_n, const PlantObservation& observation,
                                            const Problem& plant, const std::string& plant_type);
// simulate with an observer: the observer runs the config's model, which must be the policy's
// network.
std::string ObserverNetworkIssue(int policy_n, const Problem& network, const std::string& model_at);
// simulate with saturation: the bounds are of the plant's controls.
std::string SaturationIssue(const ControlBounds& bounds, const Problem& plant);

// mpc: a plant of another n than the model's must be seen through map (null: it has none) of
// at most the model's n coordinates.
std::string MpcObservationIssue(const Problem& model, const Problem& plant, const Observation* map,
                                const std::string& plant_type, const std::string& model_at);
// mpc: an observer is given only for a model that sees the plant through an observation.
std::string MpcObserverIssue(const Problem& model, const Problem& plant, bool observer_given);
// mpc: the model and the plant have the same controls.
std::string MpcControlIssue(const Problem& model, const Problem& plant);

}  // namespace ddpd
