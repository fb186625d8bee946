// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/config/registry/model_types/cartpole.hpp"

#include <cmath>

#include "ddpd/models/cartpole_dynamics.hpp"
#include "ddpd/plants/cartpole_observation.hpp"
#include "ddpd/plants/upright_angle.hpp"

namespace ddpd::io {

std::shared_ptr<const DelayedDynamics> CartPoleModelSpec::BuildDynamics(const ModelConfig&) const {
  return std::make_shared<CartPoleDynamics>(parameters);
}

void CartPoleModelSpec::AddJson(const ModelConfig&, nlohmann::json& model) const {
  const CartPoleParameters& p = parameters;
  model.update({{"cart_mass", p.cart_mass},
                {"pole_mass", p.pole_mass},
                {"pole_length", p.pole_length},
                {"gravity", p.gravity},
                {"cart_friction", p.cart_friction},
                {"pole_friction", p.pole_friction},
                {"substeps", p.substeps},
                {"observation_scale", p.observation_scale},
                {"position_scale", p.position_scale}});
}

std::string CartPoleModelSpec::RestHistory(const ModelConfig&, Matrix& history) const {
  history = Matrix::Zero(4, 1);
  return "";
}

std::shared_ptr<const Observation> CartPoleModelSpec::PlantObservation() const {
  return std::make_shared<CartPolePositionObservation>(parameters.position_scale,
                                                       parameters.observation_scale);
}

std::vector<std::string> CartPoleModelSpec::StateNames(const ModelConfig&) const {
  return {"x", "theta", "x_dot", "theta_dot"};
}

namespace {

ModelSizesKnown Read(MapReader& section, ModelConfig& m) {
  auto spec = std::make_shared<CartPoleModelSpec>();
  CartPoleParameters& p = spec->parameters;
  // The same bounds as ValidateCartPoleParameters.
  p.cart_mass = NumberIn(section, "cart_mass", p.cart_mass, 0, true);
  p.pole_mass = NumberIn(section, "pole_mass", p.pole_mass, 0, true);
  p.pole_length = NumberIn(section, "pole_length", p.pole_length, 0, true);
  p.gravity = NumberIn(section, "gravity", p.gravity, 0, false);
  p.cart_friction = NumberIn(section, "cart_friction", p.cart_friction, 0, false);
  p.pole_friction = NumberIn(section, "pole_friction", p.pole_friction, 0, false);
  p.dt = NumberIn(section, "dt", p.dt, 0, true);
  p.substeps = static_cast<int>(IntegerIn(section, "substeps", p.substeps, 1, 100000));
  p.observation_scale =
      NumberIn(section, "observation_scale", p.observation_scale, 0, true, 1, true);
  p.position_scale = NumberIn(section, "position_scale", p.position_scale, 0, true);
  return ReadUndelayedModel(section, m, "the cart-pole", p.dt, 4, 1, spec);
}

}  // namespace

const ModelTypeEntry& CartpoleModelType() {
  static const ModelTypeEntry entry{
      "cartpole",
      {"dt", "delay", "cart_mass", "pole_mass", "pole_length", "gravity", "cart_friction",
       "pole_friction", "substeps", "observation_scale", "position_scale"},
      true,
      &Read};
  return entry;
}

double CartPoleModelSpec::UprightAngleErrorDeg(ConstVectorRef state) const {
  return UprightAngleErrorDegrees(state[1]);
}

}  // namespace ddpd::io
