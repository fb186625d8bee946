// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The cart-pole: a cart of mass M on a horizontal track, pushed by a horizontal force u (N), with
// a pole of length l pivoting on it whose mass m sits at its tip (a massless rod). State
// (x, theta, x_dot, theta_dot); theta = 0 hanging, theta = pi upright; x in m, theta in rad.
// Viscous friction b_c on the cart (N s/m) and b_p at the pivot (N m s). With s = sin theta,
// c = cos theta, the Lagrange equations
//   (M + m) x_ddot + m l c theta_ddot - m l s theta_dot^2 = u - b_c x_dot
//   m l c x_ddot + m l^2 theta_ddot + m g l s            = -b_p theta_dot
// solved for the accelerations (determinant m l^2 (M + m s^2) > 0):
//   r1 = u - b_c x_dot + m l s theta_dot^2,   r2 = -m g l s - b_p theta_dot
//   x_ddot     = (r1 - c r2 / l) / (M + m s^2)
//   theta_ddot = ((M + m) r2 - m l c r1) / (m l^2 (M + m s^2))
// A step of dt is `substeps` classical RK4 steps of dt / substeps, control held constant.
// The right-hand side and the step are templates on the scalar type, so that the same code run
// on Dual2 numbers (models/second_order_dual.hpp) gives the exact derivatives of the RK4 map.
//
// What a network trained on it sees (plants/cartpole_observation.hpp), positions only:
//   y = (position_scale x, observation_scale sin theta, -observation_scale cos theta)
// the cart's position and the pole tip's position relative to the cart (in pole lengths), each
// scaled into tanh's range.

#include <array>
#include <cmath>

#include "ddpd/models/rk4_step.hpp"

namespace ddpd {

struct CartPoleParameters {
  double cart_mass = 1.0;       // M, kg
  double pole_mass = 0.1;       // m, kg (at the tip)
  double pole_length = 0.5;     // l, m (pivot to the tip mass)
  double gravity = 9.8;         // m/s^2
  double cart_friction = 0.1;   // b_c, N s/m
  double pole_friction = 0.01;  // b_p, N m s
  double dt = 0.02;             // s
  int substeps = 1;
  double observation_scale = 0.9;  // the tip coordinates' scale, in (0, 1)
  double position_scale = 0.5;     // 1/m: the cart's observed position
};

template <class S>
using CartPoleState = std::array<S, 4>;

// d/dt (x, theta, x_dot, theta_dot).
template <class S>
CartPoleState<S> CartPoleRhs(const CartPoleParameters& p, const CartPoleState<S>& x, const S& u) {
  using std::cos;
  using std::sin;
  const double M = p.cart_mass, m = p.pole_mass, l = p.pole_length;
  const S s = sin(x[1]), c = cos(x[1]);
  const S r1 = u - p.cart_friction * x[2] + (m * l) * (s * (x[3] * x[3]));
  const S r2 = -(m * p.gravity * l) * s - p.pole_friction * x[3];
  const S den = M + m * (s * s);
  const S x_ddot = (r1 - c * r2 / l) / den;
  const S theta_ddot = ((M + m) * r2 - (m * l) * (c * r1)) / ((m * l * l) * den);
  return {x[2], x[3], x_ddot, theta_ddot};
}

// One step of dt (RK4 with p.substeps substeps).
template <class S>
CartPoleState<S> CartPoleStep(const CartPoleParameters& p, const CartPoleState<S>& x, const S& u) {
  return Rk4Step(
      x, p.dt, p.substeps, [&](const CartPoleState<S>& at) { return CartPoleRhs(p, at, u); },
      ElementwiseRk4Arithmetic());
}

}  // namespace ddpd
