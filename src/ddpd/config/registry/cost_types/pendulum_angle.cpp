// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/config/registry/cost_types/pendulum_angle.hpp"

namespace ddpd::io {

AngleSource PendulumAngleCostSpec::SourceFor(const ModelConfig& problem_model,
                                             const ModelConfig& model) const {
  if (angle_from && model.type == problem_model.type) return *angle_from;
  return DefaultAngleSource(model);
}

std::shared_ptr<const WindowCost> PendulumAngleCostSpec::BuildStage(
    const ModelConfig& problem_model, const ModelConfig& model) const {
  return std::make_shared<PendulumAngleCost>(SourceFor(problem_model, model), angle_weight,
                                             control_weight, target_angle, model.state_dim);
}

std::shared_ptr<const WindowCost> PendulumAngleCostSpec::BuildTerminal(
    const ModelConfig& problem_model, const ModelConfig& model) const {
  return std::make_shared<PendulumAngleCost>(SourceFor(problem_model, model), terminal_weight, 0.0,
                                             target_angle, model.state_dim);
}

nlohmann::json PendulumAngleCostSpec::ToJson(const ModelConfig& problem_model) const {
  return {{"type", "pendulum_angle"},
          {"angle_weight", angle_weight},
          {"control_weight", control_weight},
          {"terminal_weight", terminal_weight},
          {"target_angle", target_angle},
          {"angle_from", NameOf(kAngleSourceNames, SourceFor(problem_model, problem_model))}};
}

namespace {

std::shared_ptr<const CostSpec> Read(MapReader& cost, const ModelConfig& model, bool sized) {
  auto spec = std::make_shared<PendulumAngleCostSpec>();
  for (auto [key, value] : {std::pair<const char*, double*>{"angle_weight", &spec->angle_weight},
                            {"control_weight", &spec->control_weight},
                            {"terminal_weight", &spec->terminal_weight}})
    *value = NumberIn(cost, key, *value, 0, false);
  spec->target_angle = cost.Number("target_angle", spec->target_angle);
  spec->angle_from = cost.Choice("angle_from", kAngleSourceNames, false);
  if (sized && model.spec) {
    const AngleSource source = spec->SourceFor(model, model);
    if (const std::string why = AngleSourceIssue(model, source); !why.empty())
      cost.log().Add(cost.Has("angle_from") ? cost.Get("angle_from") : cost.node(),
                     cost.PathOf("angle_from"), why);
  }
  return spec;
}

}  // namespace

const CostTypeEntry& PendulumAngleCostType() {
  static const CostTypeEntry entry{
      "pendulum_angle",
      {"angle_weight", "control_weight", "terminal_weight", "target_angle", "angle_from"},
      &Read};
  return entry;
}

}  // namespace ddpd::io
