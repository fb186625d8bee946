// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The true pendulum of the paper's Section V: state (theta, theta_dot), theta = 0 hanging,
// theta = pi upright; the input acts as an angular acceleration:
//   theta_ddot = -(g / l) sin(theta) - c / (m l^2) theta_dot + u
// Defaults follow the paper authors' reference implementation (dt = 0.02 s, l = 1, m = 0.1,
// c = 0.01, g = 9.8). A step of dt is `substeps` classical RK4 steps of dt / substeps.
// The network sees only positions: visible = scale * (sin theta, -cos theta), in (-1, 1).

#include <cmath>

#include "ddpd/core/window.hpp"
#include "ddpd/models/rk4_step.hpp"

namespace ddpd {

struct PendulumParameters {
  double mass = 0.1;
  double length = 1.0;
  double damping = 0.01;
  double gravity = 9.8;
  double dt = 0.02;
  int substeps = 1;
  double observation_scale = 0.9;  // keeps the visible coordinates inside tanh's range
};

// d/dt (theta, theta_dot).
inline Eigen::Vector2d PendulumRhs(const PendulumParameters& p, const Eigen::Vector2d& x,
                                   double u) {
  const double inertia = p.mass * p.length * p.length;
  return {x[1], -(p.gravity / p.length) * std::sin(x[0]) - p.damping / inertia * x[1] + u};
}

// One step of dt (RK4 with p.substeps substeps), control held constant.
inline Eigen::Vector2d PendulumStep(const PendulumParameters& p, const Eigen::Vector2d& x,
                                    double u) {
  return Rk4Step(
      x, p.dt, p.substeps, [&](const Eigen::Vector2d& at) { return PendulumRhs(p, at, u); },
      VectorRk4Arithmetic());
}

// What the network is trained on and what its visible states mean.
inline Eigen::Vector2d PendulumObservation(const PendulumParameters& p, double theta) {
  return {p.observation_scale * std::sin(theta), -p.observation_scale * std::cos(theta)};
}

}  // namespace ddpd
