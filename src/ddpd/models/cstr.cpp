// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/models/cstr.hpp"

#include <cmath>

namespace ddpd {
namespace {

// Arrhenius factor E(T) = exp(25 T / (T + 2)) and its first two derivatives in T.
struct Arrhenius {
  double value, d1, d2;
  explicit Arrhenius(double T) {
    const double s = T + 2.0;
    value = std::exp(25.0 * T / s);
    const double g1 = 50.0 / (s * s);        // d/dT of 25T/(T+2)
    const double g2 = -100.0 / (s * s * s);  // d2/dT2
    d1 = value * g1;
    d2 = value * (g1 * g1 + g2);
  }
};

}  // namespace

void TwoStageCstr::Rhs(ConstVectorRef x, ConstVectorRef xd, ConstVectorRef u,
                       VectorRef xdot) const {
  const double R1 = (x[0] + 0.5) * Arrhenius(x[1]).value;
  const double R2 = (x[2] + 0.25) * Arrhenius(x[3]).value;
  xdot[0] = 0.5 - x[0] - R1;
  xdot[1] = -2.0 * (x[1] + 0.25) - u[0] * (x[1] + 0.25) + R1;
  xdot[2] = xd[0] - x[2] - R2 + 0.25;
  xdot[3] = xd[1] - 2.0 * x[3] - u[1] * (x[3] + 0.25) + R2 - 0.25;
}

void TwoStageCstr::RhsJacobian(ConstVectorRef x, ConstVectorRef, ConstVectorRef u,
                               MatrixRef J) const {
  const Arrhenius E1(x[1]), E2(x[3]);
  // Partials of R1 in (x1, x2) and R2 in (x3, x4).
  const double r1_x1 = E1.value, r1_x2 = (x[0] + 0.5) * E1.d1;
  const double r2_x3 = E2.value, r2_x4 = (x[2] + 0.25) * E2.d1;
  J.setZero();
  // Columns 0..3: x, 4..7: x_delayed, 8..9: u.
  J(0, 0) = -1.0 - r1_x1;
  J(0, 1) = -r1_x2;
  J(1, 0) = r1_x1;
  J(1, 1) = -2.0 - u[0] + r1_x2;
  J(2, 2) = -1.0 - r2_x3;
  J(2, 3) = -r2_x4;
  J(3, 2) = r2_x3;
  J(3, 3) = -2.0 - u[1] + r2_x4;
  J(2, 4) = 1.0;  // x1(t - tau)
  J(3, 5) = 1.0;  // x2(t - tau)
  J(1, 8) = -(x[1] + 0.25);
  J(3, 9) = -(x[3] + 0.25);
}

void TwoStageCstr::RhsHessianContraction(ConstVectorRef x, ConstVectorRef, ConstVectorRef,
                                         ConstVectorRef lambda, MatrixRef H) const {
  const Arrhenius E1(x[1]), E2(x[3]);
  // R1 enters F1 with -1 and F2 with +1; R2 enters F3 with -1 and F4 with +1.
  const double w1 = lambda[1] - lambda[0], w2 = lambda[3] - lambda[2];
  H.setZero();
  H(0, 1) = H(1, 0) = w1 * E1.d1;        // d2R1/dx1dx2
  H(1, 1) = w1 * (x[0] + 0.5) * E1.d2;   // d2R1/dx2^2
  H(2, 3) = H(3, 2) = w2 * E2.d1;        // d2R2/dx3dx4
  H(3, 3) = w2 * (x[2] + 0.25) * E2.d2;  // d2R2/dx4^2
  H(1, 8) = H(8, 1) = -lambda[1];        // -u1 (x2 + 0.25)
  H(3, 9) = H(9, 3) = -lambda[3];        // -u2 (x4 + 0.25)
}

}  // namespace ddpd
