// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// cost.type pendulum_angle: models/pendulum_angle_cost.hpp on the current state.
//   L = angle_weight (1 - cos(theta - target_angle)) + 1/2 control_weight |u|^2,
//   L_N = terminal_weight (1 - cos(theta_N - target_angle)).

#include <optional>

#include "ddpd/config/registry/cost_registry.hpp"
#include "ddpd/models/pendulum_angle_cost.hpp"

namespace ddpd::io {

class PendulumAngleCostSpec final : public CostSpec {
 public:
  double angle_weight = 1.0;
  double control_weight = 0.0008;
  double terminal_weight = 0.0;
  double target_angle = 3.14159265358979323846;  // pi: upright
  std::optional<AngleSource> angle_from;         // absent: the model's default

  // Where the angle is read for `model`: angle_from if given and the model is of the problem's
  // own type, else the model's default (visible for a network, state otherwise), so a pendulum
  // plant under a network problem reads its own theta.
  AngleSource SourceFor(const ModelConfig& problem_model, const ModelConfig& model) const;

  std::shared_ptr<const WindowCost> BuildStage(const ModelConfig& problem_model,
                                               const ModelConfig& model) const override;
  std::shared_ptr<const WindowCost> BuildTerminal(const ModelConfig& problem_model,
                                                  const ModelConfig& model) const override;
  nlohmann::json ToJson(const ModelConfig& problem_model) const override;
};

}  // namespace ddpd::io
