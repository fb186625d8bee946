// SPDX-License-Identifier: BSD-3-Clause
// The rules by which ddpd simulate and ddpd mpc accept a plant (sim/plant_fit.hpp): each holds
// for a fitting plant and names both sizes when it fails. The end-to-end messages, with their
// config locations, are checked by test_io_simulate and test_io_mpc.

#include <catch2/catch.hpp>

#include "ddpd/models/linear_delayed.hpp"
#include "ddpd/plants/pendulum_observation.hpp"
#include "ddpd/sim/plant_fit.hpp"

using namespace ddpd;

namespace {

// Only the sizes matter to the rules: x_{i+1} = 0 x_i + 0 u_i.
Problem SizedProblem(int n, int m) {
  Problem p;
  p.dynamics = std::make_shared<LinearDelayedDynamics>(std::vector<Matrix>{Matrix::Zero(n, n)},
                                                       Matrix::Zero(n, m), Vector::Zero(n));
  return p;
}

// A map of plant_n states to dim coordinates (only its sizes and name are read).
class SizedObservation final : public Observation {
 public:
  SizedObservation(int plant_n, int dim) : plant_n_(plant_n), dim_(dim) {}
  std::string name() const override { return "sized"; }
  int plant_state_dim() const override { return plant_n_; }
  int dim() const override { return dim_; }
  void Map(ConstVectorRef, VectorRef y, ObservationScratch*) const override { y.setZero(); }
  void Jacobian(ConstVectorRef, MatrixRef jacobian, ObservationScratch*) const override {
    jacobian.setZero();
  }
  Vector RestValue() const override { return Vector::Zero(dim_); }

 private:
  int plant_n_, dim_;
};

}  // namespace

TEST_CASE("simulate: the policy sees the plant through a map only when their sizes differ") {
  const auto pendulum = std::make_shared<PendulumPositionObservation>(0.9);
  CHECK(PolicyObservationMap(8, 2, nullptr, pendulum) == pendulum);
  CHECK(PolicyObservationMap(2, 2, nullptr, pendulum) == nullptr);  // the whole state
  CHECK(PolicyObservationMap(8, 2, nullptr, nullptr) == nullptr);   // the plant has no map
  // A policy with fewer states than the map's coordinates cannot use it.
  CHECK(PolicyObservationMap(1, 2, nullptr, pendulum) == nullptr);
}

TEST_CASE("simulate: the network's own map comes first when it is of this plant") {
  const auto plant_map = std::make_shared<PendulumPositionObservation>(0.9);
  const auto network_map = std::make_shared<SizedObservation>(2, 1);
  CHECK(PolicyObservationMap(8, 2, network_map, plant_map) == network_map);
  const auto other_plant = std::make_shared<SizedObservation>(4, 1);
  CHECK(PolicyObservationMap(8, 2, other_plant, plant_map) == plant_map);
}

TEST_CASE("simulate: an observer needs a map") {
  const Problem plant = SizedProblem(2, 1);
  PlantObservation observation;
  CHECK(ObserverWithoutObservationIssue(2, observation, plant, "pendulum") ==
        "expected none: an observer needs a policy solved on a network (n = 2) driving a plant "
        "seen through "
        "an observation (the pendulum plant has n = 2)");
  observation.map = std::make_shared<PendulumPositionObservation>(0.9);
  CHECK(ObserverWithoutObservationIssue(8, observation, plant, "pendulum").empty());
}

TEST_CASE("simulate: the observer's network is the policy's") {
  const Problem network = SizedProblem(6, 1);
  CHECK(ObserverNetworkIssue(6, network, "model at c.yaml:2:3").empty());
  CHECK(ObserverNetworkIssue(8, network, "model at c.yaml:2:3") ==
        "expected the config's model to be the policy's network (n = 8), found n = 6 (model at "
        "c.yaml:2:3)");
}

TEST_CASE("simulate: saturation bounds are of the plant's controls") {
  const Problem plant = SizedProblem(2, 2);
  ControlBounds bounds;
  bounds.lower = Vector::Constant(2, -1.0);
  bounds.upper = Vector::Constant(2, 1.0);
  CHECK(SaturationIssue(bounds, plant).empty());
  bounds.lower = Vector::Constant(1, -1.0);
  bounds.upper = Vector::Constant(1, 1.0);
  CHECK(SaturationIssue(bounds, plant) == "expected bounds for the plant's m = 2 controls");
}

TEST_CASE("mpc: a plant of another n is seen through a map of at most the model's n coordinates") {
  const Problem model = SizedProblem(3, 1), plant = SizedProblem(2, 1), same = SizedProblem(3, 1);
  const PendulumPositionObservation pendulum(0.9);
  CHECK(MpcObservationIssue(model, same, nullptr, "linear", "model at c.yaml:1:1").empty());
  CHECK(MpcObservationIssue(model, plant, &pendulum, "pendulum", "model at c.yaml:1:1").empty());
  const std::string none =
      MpcObservationIssue(model, plant, nullptr, "linear", "model at c.yaml:1:1");
  CHECK(
      none ==
      "expected a plant with the model's n = 3 states (model at c.yaml:1:1) or one seen through an "
      "observation of at most that many coordinates, found a linear plant of n = 2");
  const SizedObservation wide(2, 4);
  CHECK(MpcObservationIssue(model, plant, &wide, "linear", "model at c.yaml:1:1") == none);
  const SizedObservation exact(2, 3);
  CHECK(MpcObservationIssue(model, plant, &exact, "linear", "model at c.yaml:1:1").empty());
}

TEST_CASE("mpc: an observer only for a model that sees the plant through an observation") {
  const Problem model = SizedProblem(2, 1), plant = SizedProblem(2, 1),
                network = SizedProblem(8, 1);
  CHECK(MpcObserverIssue(model, plant, false).empty());
  CHECK(MpcObserverIssue(network, plant, true).empty());
  CHECK(MpcObserverIssue(model, plant, true) ==
        "expected no observer: the model has the plant's n = 2 states and re-solves from the "
        "measured window "
        "(the observer is for a network model on a plant seen through an observation)");
}

TEST_CASE("mpc: the model and the plant have the same controls") {
  CHECK(MpcControlIssue(SizedProblem(2, 1), SizedProblem(2, 1)).empty());
  CHECK(MpcControlIssue(SizedProblem(2, 1), SizedProblem(2, 2)) ==
        "expected a plant with the model's m = 1 controls, found m = 2");
}
