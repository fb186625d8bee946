// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// model.type pendulum: the true pendulum (models/pendulum_dynamics.hpp), k = 0, n = 2, m = 1.
// Its parameters are read by one reader, shared with the `pendulum:` section of a training
// config, with the rules of ValidatePendulumParameters.

#include "ddpd/config/registry/model_registry.hpp"
#include "ddpd/models/pendulum.hpp"

namespace ddpd::io {

class PendulumModelSpec final : public ModelSpec,
                                public HasRestWindow,
                                public ObservedPlant,
                                public UprightPlant,
                                public AngleSourceRules {
 public:
  PendulumParameters parameters;

  std::shared_ptr<const DelayedDynamics> BuildDynamics(const ModelConfig& model) const override;
  void AddJson(const ModelConfig& model, nlohmann::json& json) const override;
  // Hanging at rest: (theta, theta_dot) = (0, 0).
  std::string RestHistory(const ModelConfig& model, Matrix& history) const override;
  // Positions only: scale (sin theta, -cos theta).
  std::shared_ptr<const Observation> PlantObservation() const override;
  std::string AngleSourceIssue(const ModelConfig& model, AngleSource source) const override;
  std::vector<std::string> StateNames(const ModelConfig&) const override {
    return {"theta", "theta_dot"};
  }
  // |theta - pi| wrapped into [0, 180] degrees (theta = 0 hangs, pi is upright).
  double UprightAngleErrorDeg(ConstVectorRef state) const override;
};

// mass, length, damping, gravity, dt, substeps, observation_scale: every key optional, each
// checked against the rule of ValidatePendulumParameters. Does not call Finish().
void ReadPendulumParameters(MapReader& section, PendulumParameters& p);
nlohmann::json PendulumParametersJson(const PendulumParameters& p, bool with_dt);

}  // namespace ddpd::io
