// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The cart-pole seen by positions only (the paper's network experiment): the cart's position and
// the pole tip's position relative to the cart, in pole lengths, each scaled into tanh's range:
//   y = (ps x, os sin theta, -os cos theta)
//   H = [ps 0 0 0; 0 os cos theta 0 0; 0 os sin theta 0 0]
// (ps = position_scale, os = observation_scale). The rest value is the hanging pole over the
// cart at x = 0: y = (0, 0, -os).

#include <cmath>

#include "ddpd/plants/observation.hpp"

namespace ddpd {

class CartPolePositionObservation final : public Observation {
 public:
  CartPolePositionObservation(double position_scale, double observation_scale)
      : position_scale_(position_scale), scale_(observation_scale) {}
  std::string name() const override { return "cartpole_positions"; }
  int plant_state_dim() const override { return 4; }
  int dim() const override { return 3; }
  void Map(ConstVectorRef x, VectorRef y, ObservationScratch*) const override {
    y[0] = position_scale_ * x[0];
    y[1] = scale_ * std::sin(x[1]);
    y[2] = -scale_ * std::cos(x[1]);
  }
  void Jacobian(ConstVectorRef x, MatrixRef jacobian, ObservationScratch*) const override {
    jacobian.setZero();
    jacobian(0, 0) = position_scale_;
    jacobian(1, 1) = scale_ * std::cos(x[1]);
    jacobian(2, 1) = scale_ * std::sin(x[1]);
  }
  Vector RestValue() const override { return Eigen::Vector3d(0.0, 0.0, -scale_); }

 private:
  double position_scale_, scale_;
};

}  // namespace ddpd
