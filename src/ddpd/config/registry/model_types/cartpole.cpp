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
  return std::make_shared<CartPolePositionObservation>(parameters.position_scale, parameters.observation_scale);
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
  p.observation_scale = NumberIn(section, "observation_scale", p.observation_scale, 0, true, 1, true);
  p.position_scale = NumberIn(section, "position_scale", p.position_scale, 0, true);
  if (const auto delay = section.Number("delay", false); delay && *delay != 0)
    section.log().Add(section.Get("delay"), section.PathOf("delay"),
                      "the cart-pole has no delay (k = 0): leave delay out or set it to 0, found " +
                          DescribeNumber(*delay));
  m.dt = p.dt;
  m.delay = 0;
  m.delay_steps = 0;
  m.state_dim = 4;
  m.control_dim = 1;
  m.spec = spec;
  return {true, true};
}

}  // namespace

const ModelTypeEntry& CartpoleModelType() {
  static const ModelTypeEntry entry{"cartpole",
                                    {"dt", "delay", "cart_mass", "pole_mass", "pole_length", "gravity",
                                     "cart_friction", "pole_friction", "substeps", "observation_scale",
                                     "position_scale"},
                                    true,
                                    &Read};
  return entry;
}

std::optional<double> CartPoleModelSpec::UprightAngleErrorDeg(ConstVectorRef state) const {
  return UprightAngleErrorDegrees(state[1]);
}

}  // namespace ddpd::io
