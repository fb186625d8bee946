// SPDX-License-Identifier: BSD-3-Clause
// What only some model types have (config/registry/model_capabilities.hpp): which types answer
// which interface, and the answer for a type without it (no rest window, the whole state seen,
// no upright angle, no recorded plant, the angle read from the state).

#include <catch2/catch.hpp>

#include "ddpd/config/problem_config.hpp"
#include "ddpd/config/registry/model_capabilities.hpp"

using namespace ddpd;
using namespace ddpd::io;

namespace {

ModelConfig ModelOf(const std::string& model_section,
                    const std::string& initial = "initial_state: at_rest") {
  return ParseProblemConfig(
             "model: " + model_section + "\n" + initial +
                 "\nhorizon: 5\ncost: {state_weight: 1, control_weight: 1, terminal_weight: 1}\n",
             "test.yaml")
      .model;
}

const char* const kLinear =
    "{type: linear, dt: 0.1, A: [[[1.0, 0.0], [0.0, 1.0]]], B: [[0.0], [1.0]]}";

}  // namespace

TEST_CASE("model capabilities: the pendulum has them all but a recorded plant") {
  const ModelConfig pendulum = ModelOf("{type: pendulum}");
  CHECK(pendulum.As<HasRestWindow>() != nullptr);
  CHECK(pendulum.As<ObservedPlant>() != nullptr);
  CHECK(pendulum.As<UprightPlant>() != nullptr);
  CHECK(pendulum.As<AngleSourceRules>() != nullptr);
  CHECK(pendulum.As<RecordedNetworkPlant>() == nullptr);
  Matrix rest;
  CHECK(RestHistory(pendulum, rest).empty());
  CHECK(rest == Matrix::Zero(2, 1));
  CHECK_FALSE(RestIsDefaultHistory(pendulum));
  REQUIRE(BuiltinObservation(pendulum) != nullptr);
  CHECK(BuiltinObservation(pendulum)->name() == "pendulum");
  CHECK(pendulum.As<UprightPlant>()->UprightAngleErrorDeg(Vector::Zero(2)) == 180.0);  // hanging
  CHECK(RecordedPlant(pendulum) == nullptr);
  CHECK(VisibleObservation(pendulum) == nullptr);
  CHECK(DefaultAngleSource(pendulum) == AngleSource::kState);
  CHECK(AngleSourceIssue(pendulum, AngleSource::kState).empty());
  CHECK(AngleSourceIssue(pendulum, AngleSource::kVisible).find("use angle_from: state") !=
        std::string::npos);
}

TEST_CASE("model capabilities: the cart-pole has a rest window, an observation and a pole") {
  const ModelConfig cartpole = ModelOf("{type: cartpole}");
  CHECK(cartpole.As<HasRestWindow>() != nullptr);
  CHECK(cartpole.As<UprightPlant>() != nullptr);
  CHECK(cartpole.As<AngleSourceRules>() == nullptr);
  REQUIRE(BuiltinObservation(cartpole) != nullptr);
  CHECK(BuiltinObservation(cartpole)->dim() == 3);
  Matrix rest;
  CHECK(RestHistory(cartpole, rest).empty());
  CHECK(rest == Matrix::Zero(4, 1));
  // (x, theta, ...): the pole's angle is the second state.
  Vector upright = Vector::Zero(4);
  upright[1] = 3.14159265358979323846;
  CHECK(cartpole.As<UprightPlant>()->UprightAngleErrorDeg(upright) == Approx(0.0).margin(1e-12));
}

TEST_CASE("model capabilities: a type without them gets every default") {
  const ModelConfig linear = ModelOf(kLinear, "initial_state: [0, 0]");
  CHECK(linear.As<HasRestWindow>() == nullptr);
  CHECK(linear.As<ObservedPlant>() == nullptr);
  CHECK(linear.As<UprightPlant>() == nullptr);
  CHECK(linear.As<RecordedNetworkPlant>() == nullptr);
  CHECK(linear.As<AngleSourceRules>() == nullptr);
  Matrix rest;
  CHECK(RestHistory(linear, rest) ==
        "at_rest is defined for model types rnn, pendulum and cartpole only; give n numbers");
  CHECK_FALSE(RestIsDefaultHistory(linear));
  CHECK(BuiltinObservation(linear) == nullptr);
  CHECK(RecordedPlant(linear) == nullptr);
  CHECK(VisibleObservation(linear) == nullptr);
  CHECK(DefaultAngleSource(linear) == AngleSource::kState);
  CHECK(AngleSourceIssue(linear, AngleSource::kVisible).empty());  // n = 2
}

TEST_CASE("model capabilities: visible coordinates need two states on any model") {
  ModelConfig one_state;
  one_state.state_dim = 1;
  CHECK(AngleSourceIssue(one_state, AngleSource::kVisible) ==
        "the angle from visible coordinates needs n >= 2 states, the model has 1");
  CHECK(AngleSourceIssue(one_state, AngleSource::kState).empty());
}
