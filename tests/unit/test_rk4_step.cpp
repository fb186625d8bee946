// SPDX-License-Identifier: BSD-3-Clause
// The RK4 step the pendulum and the cart-pole share (models/rk4_step.hpp). On x' = lambda x a
// classical RK4 step multiplies by the Taylor polynomial 1 + z + z^2/2 + z^3/6 + z^4/24 of
// z = lambda h: a wrong stage coefficient or weight changes it at order h^2..h^4.

#include <Eigen/Core>
#include <array>
#include <catch2/catch.hpp>

#include "ddpd/models/rk4_step.hpp"
#include "ddpd/models/second_order_dual.hpp"

namespace ddpd {
namespace test {
namespace {

double Rk4Factor(double z) { return 1 + z + z * z / 2 + z * z * z / 6 + z * z * z * z / 24; }

TEST_CASE("rk4 step: one step of x' = lambda x is the fourth-order Taylor factor", "[rk4]") {
  const double lambda = -1.7, dt = 0.3;
  const auto rhs = [&](const std::array<double, 1>& x) {
    return std::array<double, 1>{lambda * x[0]};
  };
  const auto one = Rk4Step(std::array<double, 1>{2.0}, dt, 1, rhs, ElementwiseRk4Arithmetic());
  CHECK(one[0] == Approx(2.0 * Rk4Factor(lambda * dt)).epsilon(1e-14));
  const auto three = Rk4Step(std::array<double, 1>{2.0}, dt, 3, rhs, ElementwiseRk4Arithmetic());
  const double f = Rk4Factor(lambda * dt / 3);
  CHECK(three[0] == Approx(2.0 * f * f * f).epsilon(1e-14));
}

TEST_CASE("rk4 step: the vector and elementwise arithmetic give the same bits", "[rk4]") {
  // x' = (x_1, -x_0): a rotation.
  const auto vector_rhs = [](const Eigen::Vector2d& x) { return Eigen::Vector2d(x[1], -x[0]); };
  const auto array_rhs = [](const std::array<double, 2>& x) {
    return std::array<double, 2>{x[1], -x[0]};
  };
  const Eigen::Vector2d v =
      Rk4Step(Eigen::Vector2d(0.4, -1.1), 0.05, 2, vector_rhs, VectorRk4Arithmetic());
  const auto a =
      Rk4Step(std::array<double, 2>{0.4, -1.1}, 0.05, 2, array_rhs, ElementwiseRk4Arithmetic());
  CHECK(v[0] == a[0]);
  CHECK(v[1] == a[1]);
}

TEST_CASE("rk4 step: on Dual2 numbers, the derivatives of the discrete map", "[rk4]") {
  // x' = lambda x: d x_next / d x_0 is the Taylor factor, the second derivative 0, and the value
  // the double step's, bit for bit.
  using D = Dual2<1>;
  const double lambda = 0.8, dt = 0.2;
  const auto rhs = [&](const std::array<D, 1>& x) { return std::array<D, 1>{lambda * x[0]}; };
  const auto next =
      Rk4Step(std::array<D, 1>{D::Variable(1.5, 0)}, dt, 2, rhs, ElementwiseRk4Arithmetic());
  const auto plain = Rk4Step(
      std::array<double, 1>{1.5}, dt, 2,
      [&](const std::array<double, 1>& x) { return std::array<double, 1>{lambda * x[0]}; },
      ElementwiseRk4Arithmetic());
  CHECK(next[0].v == plain[0]);
  const double f = Rk4Factor(lambda * dt / 2);
  CHECK(next[0].g[0] == Approx(f * f).epsilon(1e-14));
  CHECK(next[0].h(0, 0) == 0.0);
}

}  // namespace
}  // namespace test
}  // namespace ddpd
