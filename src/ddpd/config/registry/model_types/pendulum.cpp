// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/config/registry/model_types/pendulum.hpp"

#include <cmath>

#include "ddpd/models/pendulum_dynamics.hpp"
#include "ddpd/plants/pendulum_observation.hpp"
#include "ddpd/plants/upright_angle.hpp"

namespace ddpd::io {

std::shared_ptr<const DelayedDynamics> PendulumModelSpec::BuildDynamics(const ModelConfig&) const {
  return std::make_shared<PendulumDynamics>(parameters);
}

void PendulumModelSpec::AddJson(const ModelConfig&, nlohmann::json& model) const {
  model.update(PendulumParametersJson(parameters, /*with_dt=*/false));
}

std::string PendulumModelSpec::RestHistory(const ModelConfig&, Matrix& history) const {
  history = Matrix::Zero(2, 1);
  return "";
}

std::shared_ptr<const Observation> PendulumModelSpec::PlantObservation() const {
  return std::make_shared<PendulumPositionObservation>(parameters.observation_scale);
}

double PendulumModelSpec::UprightAngleErrorDeg(ConstVectorRef state) const {
  return UprightAngleErrorDegrees(state[0]);
}

std::string PendulumModelSpec::AngleSourceIssue(const ModelConfig&, AngleSource source) const {
  if (source == AngleSource::kVisible)
    return "the pendulum's state is (theta, theta_dot), not visible coordinates (sin theta, -cos "
           "theta): use "
           "angle_from: state";
  return "";
}

void ReadPendulumParameters(MapReader& map, PendulumParameters& p) {
  p.mass = NumberIn(map, "mass", p.mass, 0, true);
  p.length = NumberIn(map, "length", p.length, 0, true);
  p.damping = NumberIn(map, "damping", p.damping, 0, false);
  p.gravity = NumberIn(map, "gravity", p.gravity, 0, false);
  p.dt = NumberIn(map, "dt", p.dt, 0, true);
  p.substeps = static_cast<int>(IntegerIn(map, "substeps", p.substeps, 1, 100000));
  p.observation_scale = NumberIn(map, "observation_scale", p.observation_scale, 0, true, 1, true);
}

nlohmann::json PendulumParametersJson(const PendulumParameters& p, bool with_dt) {
  nlohmann::json json = {
      {"mass", p.mass}, {"length", p.length}, {"damping", p.damping}, {"gravity", p.gravity}};
  if (with_dt) json["dt"] = p.dt;
  json["substeps"] = p.substeps;
  json["observation_scale"] = p.observation_scale;
  return json;
}

namespace {

ModelSizesKnown Read(MapReader& section, ModelConfig& m) {
  auto spec = std::make_shared<PendulumModelSpec>();
  ReadPendulumParameters(section, spec->parameters);
  return ReadUndelayedModel(section, m, "the pendulum", spec->parameters.dt, 2, 1, spec);
}

}  // namespace

const ModelTypeEntry& PendulumModelType() {
  static const ModelTypeEntry entry{
      "pendulum",
      {"dt", "delay", "mass", "length", "damping", "gravity", "substeps", "observation_scale"},
      true,
      &Read};
  return entry;
}

}  // namespace ddpd::io
