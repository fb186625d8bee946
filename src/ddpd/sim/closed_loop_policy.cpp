// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/sim/closed_loop_policy.hpp"

#include <algorithm>
#include <sstream>

namespace ddpd {

void ApplyFeedbackSelection(const FeedbackSelection& selection, ClosedLoopPolicy& policy) {
  using Mode = FeedbackSelection::Mode;
  if (selection.mode == Mode::kAll) return;
  const int n = policy.state_dim(), blocks = policy.num_blocks();
  for (Matrix& gain : policy.gains) {
    for (int j = 0; j < blocks; ++j) {
      const bool block_kept = selection.mode == Mode::kSelected &&
                              (selection.all_blocks ||
                               std::count(selection.blocks.begin(), selection.blocks.end(), j) > 0);
      for (int c = 0; c < n; ++c) {
        const bool kept =
            block_kept && (selection.all_states ||
                           std::count(selection.states.begin(), selection.states.end(), c) > 0);
        if (!kept) gain.col(j * n + c).setZero();
      }
    }
  }
}

std::vector<PolicyFitIssue> PolicyFitIssues(const Problem& plant, const ClosedLoopPolicy& policy,
                                            const PlantObservation& observation,
                                            const FeedbackSelection& selection) {
  std::vector<PolicyFitIssue> issues;
  const auto str = [](auto v) { return std::to_string(v); };
  const int plant_n = plant.dynamics ? plant.state_dim() : 0;
  const int plant_m = plant.dynamics ? plant.control_dim() : 0;
  if (!observation.map && policy.state_dim() != plant_n)
    issues.push_back({"problem.state_dim", "the plant's n = " + str(plant_n),
                      "the policy's n = " + str(policy.state_dim())});
  if (observation.map && observation.map->plant_state_dim() != plant_n)
    issues.push_back({"observation",
                      "an observation of the plant's n = " + str(plant_n) + " states",
                      "one of " + str(observation.map->plant_state_dim()) + " states (" +
                          observation.map->name() + ")"});
  if (observation.map && (observation.dim() < 1 || observation.dim() > policy.state_dim()))
    issues.push_back(
        {"observation",
         "an observation of 1.." + str(policy.state_dim()) + " coordinates (the policy's n)",
         str(observation.dim()) + " (" + observation.map->name() + ")"});
  if (observation.observer() && observation.network->state_dim() != policy.state_dim())
    issues.push_back({"observer",
                      "a network of the policy's n = " + str(policy.state_dim()) + " states",
                      "n = " + str(observation.network->state_dim())});
  if (policy.control_dim() != plant_m)
    issues.push_back({"problem.control_dim", "the plant's m = " + str(plant_m),
                      "the policy's m = " + str(policy.control_dim())});
  if (policy.horizon() < plant.horizon)
    issues.push_back({"problem.horizon",
                      "a policy horizon of at least the plant's " + str(plant.horizon),
                      str(policy.horizon()) + " (the policy horizon is shorter)"});
  if (static_cast<int>(policy.gains.size()) < policy.horizon())
    issues.push_back({"problem.horizon", "one gain matrix per step (" + str(policy.horizon()) + ")",
                      str(policy.gains.size())});
  if (selection.mode == FeedbackSelection::Mode::kSelected && !selection.all_blocks)
    for (int j : selection.blocks)
      if (j < 0 || j >= policy.num_blocks()) {
        issues.push_back({"simulation.feedback.blocks",
                          "delay blocks j in 0.." + str(policy.num_blocks() - 1) +
                              " (the policy has k = " + str(policy.num_blocks() - 1) + ")",
                          str(j)});
        break;
      }
  return issues;
}

std::string CheckPolicyFitsPlant(const Problem& plant, const ClosedLoopPolicy& policy,
                                 const PlantObservation& observation,
                                 const FeedbackSelection& selection) {
  std::ostringstream out;
  for (const PolicyFitIssue& issue : PolicyFitIssues(plant, policy, observation, selection))
    out << issue.field << ": expected " << issue.expected << ", found " << issue.found << "\n";
  return out.str();
}

}  // namespace ddpd
