// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// model.type cartpole: the true cart-pole (models/cartpole_dynamics.hpp), k = 0, n = 4, m = 1.

#include "ddpd/config/registry/model_registry.hpp"
#include "ddpd/models/cartpole.hpp"

namespace ddpd::io {

class CartPoleModelSpec final : public ModelSpec,
                                public HasRestWindow,
                                public ObservedPlant,
                                public UprightPlant {
 public:
  CartPoleParameters parameters;

  std::shared_ptr<const DelayedDynamics> BuildDynamics(const ModelConfig& model) const override;
  void AddJson(const ModelConfig& model, nlohmann::json& json) const override;
  // Hanging at rest over x = 0: (0, 0, 0, 0).
  std::string RestHistory(const ModelConfig& model, Matrix& history) const override;
  // Positions only: (position_scale x, scale sin theta, -scale cos theta).
  std::shared_ptr<const Observation> PlantObservation() const override;
  std::vector<std::string> StateNames(const ModelConfig& model) const override;
  // |theta - pi| wrapped into [0, 180] degrees (theta = 0 hangs; the state is x, theta, ...).
  double UprightAngleErrorDeg(ConstVectorRef state) const override;
};

}  // namespace ddpd::io
