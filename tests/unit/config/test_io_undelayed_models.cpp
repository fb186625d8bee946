// SPDX-License-Identifier: BSD-3-Clause
// The model types without delay (pendulum, cart-pole; ReadUndelayedModel): their fixed sizes
// and k = 0, and a delay other than 0 rejected at model.delay, naming the model.

#include <catch2/catch.hpp>
#include <string>
#include <vector>

#include "ddpd/config/problem_config.hpp"

using namespace ddpd;
using namespace ddpd::io;

namespace {

std::string Config(const std::string& model) {
  return "model: " + model + "\ninitial_state: at_rest\nhorizon: 5\ncost: {type: pendulum_angle}\n";
}

std::vector<ConfigIssue> IssuesOf(const std::string& yaml) {
  try {
    ParseProblemConfig(yaml, "test.yaml");
  } catch (const ConfigError& e) {
    return e.issues();
  }
  return {};
}

}  // namespace

TEST_CASE("undelayed models: fixed sizes, k = 0, dt from their parameters") {
  const ModelConfig pendulum =
      ParseProblemConfig(Config("{type: pendulum, dt: 0.01}"), "test.yaml").model;
  CHECK(pendulum.state_dim == 2);
  CHECK(pendulum.control_dim == 1);
  CHECK(pendulum.delay_steps == 0);
  CHECK(pendulum.delay == 0);
  CHECK(pendulum.dt == 0.01);
  CHECK(pendulum.spec != nullptr);
  const ModelConfig cartpole =
      ParseProblemConfig(Config("{type: cartpole, delay: 0}"), "test.yaml").model;
  CHECK(cartpole.state_dim == 4);
  CHECK(cartpole.control_dim == 1);
  CHECK(cartpole.delay_steps == 0);
  CHECK(cartpole.spec != nullptr);
}

TEST_CASE("undelayed models: a delay other than 0 is an issue at model.delay") {
  const auto pendulum = IssuesOf(Config("{type: pendulum, delay: 0.1}"));
  REQUIRE(pendulum.size() == 1);
  CHECK(pendulum[0].key == "model.delay");
  CHECK(pendulum[0].message ==
        "the pendulum has no delay (k = 0): leave delay out or set it to 0, found 0.1");
  const auto cartpole = IssuesOf(Config("{type: cartpole, delay: 0.5}"));
  REQUIRE(cartpole.size() == 1);
  CHECK(cartpole[0].key == "model.delay");
  CHECK(cartpole[0].message ==
        "the cart-pole has no delay (k = 0): leave delay out or set it to 0, found 0.5");
}
