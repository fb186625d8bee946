// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// cost.type quadratic (the default): models/quadratic_window_cost.hpp over the delay window.

#include "ddpd/config/registry/cost_registry.hpp"
#include "ddpd/models/quadratic_window_cost.hpp"

namespace ddpd::io {

class QuadraticCostSpec final : public CostSpec {
 public:
  Matrix state_weight, control_weight, terminal_weight;  // P, R, P_N
  Vector target;                                         // x*
  CostWindow window = CostWindow::kHistory;

  std::shared_ptr<const WindowCost> BuildStage(const ModelConfig&,
                                               const ModelConfig& model) const override;
  std::shared_ptr<const WindowCost> BuildTerminal(const ModelConfig&,
                                                  const ModelConfig& model) const override;
  // The weights are sized for the problem's model: a plant must have the same n and m.
  std::string PlantIssue(const ProblemConfig& config, const ModelConfig& model) const override;
  nlohmann::json ToJson(const ModelConfig& problem_model) const override;
};

}  // namespace ddpd::io
