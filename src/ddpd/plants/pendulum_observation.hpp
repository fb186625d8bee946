// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The pendulum seen by its positions only, as the paper's network is trained:
//   y = scale (sin theta, -cos theta),   H = scale [cos theta, 0; sin theta, 0]
// The rest value is the hanging pendulum, y = (0, -scale).

#include "ddpd/models/pendulum.hpp"
#include "ddpd/plants/observation.hpp"

namespace ddpd {

class PendulumPositionObservation final : public Observation {
 public:
  explicit PendulumPositionObservation(double scale) : scale_(scale) {}
  std::string name() const override { return "pendulum"; }
  int plant_state_dim() const override { return 2; }
  int dim() const override { return 2; }
  double scale() const { return scale_; }
  void Map(ConstVectorRef x, VectorRef y, ObservationScratch*) const override {
    y[0] = scale_ * std::sin(x[0]);
    y[1] = -scale_ * std::cos(x[0]);
  }
  void Jacobian(ConstVectorRef x, MatrixRef jacobian, ObservationScratch*) const override {
    jacobian.setZero();
    jacobian(0, 0) = scale_ * std::cos(x[0]);
    jacobian(1, 0) = scale_ * std::sin(x[0]);
  }
  Vector RestValue() const override { return Eigen::Vector2d(0.0, -scale_); }

 private:
  double scale_;
};

}  // namespace ddpd
