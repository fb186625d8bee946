// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Central finite differences of an expression model's Next and Jacobian over the stacked
// variable z (active blocks, then controls), for the tests of this folder.

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>

#include "ddpd/expr/expression_dynamics.hpp"
#include "test_helpers.hpp"

namespace ddpd {
namespace test {

// The entry z[c] of window w (storage oldest-first) and controls u.
inline double& StackedEntry(const DelayedDynamics& f, WindowBuffer& w, Vector& u, int c) {
  const int n = f.state_dim(), A = f.num_active();
  if (c < A * n) return w.block(f.active_blocks()[c / n])[c % n];
  return u[c - A * n];
}

// Checks J against central differences of Next and lambda . f_zz against central differences
// of lambda^T J. h = 1e-5: the truncation error h^2 f''' / 6 ~ 1e-10 and the rounding error
// 1e-16 / h ~ 1e-11 for O(1) values and derivatives, so 1e-7 (scaled by the entry) has margin
// for the larger third derivatives of exp and the RK4 nesting.
inline void CheckAgainstDifferences(const expr::ExpressionDynamics& f, WindowBuffer w, Vector u,
                                    const Vector& lambda, double t, double tolerance = 1e-7) {
  const int n = f.state_dim(), s = f.stacked_dim();
  Matrix J(n, s), H(s, s);
  auto scratch = f.CreateScratch();
  f.JacobianAt(w.view(t), u, t, J, scratch.get());
  f.HessianContractionAt(w.view(t), u, t, lambda, H, scratch.get());
  const double h = 1e-5;
  Vector plus(n), minus(n);
  Matrix Jp(n, s), Jm(n, s);
  for (int c = 0; c < s; ++c) {
    double& z = StackedEntry(f, w, u, c);
    const double z0 = z;
    z = z0 + h;
    f.NextAt(w.view(t), u, t, plus, scratch.get());
    f.JacobianAt(w.view(t), u, t, Jp, scratch.get());
    z = z0 - h;
    f.NextAt(w.view(t), u, t, minus, scratch.get());
    f.JacobianAt(w.view(t), u, t, Jm, scratch.get());
    z = z0;
    const Vector column = (plus - minus) / (2 * h);
    const Vector hessian_column = (Jp - Jm).transpose() * lambda / (2 * h);
    for (int r = 0; r < n; ++r) {
      INFO("f row " << r << ", z column " << c);
      CHECK(std::abs(J(r, c) - column[r]) <= tolerance * std::max(1.0, std::abs(column[r])));
    }
    for (int r = 0; r < s; ++r) {
      INFO("hessian row " << r << ", column " << c);
      CHECK(std::abs(H(r, c) - hessian_column[r]) <=
            tolerance * std::max(1.0, std::abs(hessian_column[r])));
    }
  }
}

}  // namespace test
}  // namespace ddpd
