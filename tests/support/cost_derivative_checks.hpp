// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// A WindowCost's every derivative block (diagonal, declared cross pairs, state-control blocks)
// against central differences of its value over the whole window and the control.

#include <catch2/catch.hpp>
#include <functional>
#include <random>

#include "ddpd/model/window_cost.hpp"
#include "test_helpers.hpp"

namespace ddpd {
namespace test {

// As the model derivative tests: unit-scale smooth functions, central differences of step
// 1e-6 have truncation ~1e-12 and rounding ~1e-10 relative; 1e-6 leaves room for the larger
// curvature of exp and cosh terms without hiding a wrong entry (those are O(0.1) or more).
constexpr double kStep = 1e-6, kTolerance = 1e-6;

// The gradient (blocks 0..k, then u) and the full Hessian of a cost, assembled from its blocks:
// the diagonal ones, the declared cross pairs and the declared state-control blocks. Entries the
// cost does not declare stay zero, so the difference check below also checks the declarations.
inline void FullDerivatives(const WindowCost& cost, const WindowBuffer& w, const Vector& u, int n,
                            int m, int k, Vector& g, Matrix& h, double time = 0.0) {
  CostDerivatives d;
  d.Resize(n, m, k + 1);
  d.FitCoupling(n, m, cost.coupling());
  cost.Derivatives(w.view(time), u, d, nullptr);
  const int s = n * (k + 1);
  g.resize(s + m);
  for (int j = 0; j <= k; ++j) g.segment(j * n, n) = d.state_gradient.col(j);
  g.tail(m) = d.control_gradient;
  h.setZero(s + m, s + m);
  for (int j = 0; j <= k; ++j)
    if (cost.HasStateHessianBlock(j))
      h.block(j * n, j * n, n, n) = d.state_hessian.middleCols(j * n, n);
  const CostCoupling& c = cost.coupling();
  for (size_t p = 0; p < c.state_pairs.size(); ++p) {
    const auto [j, l] = c.state_pairs[p];
    h.block(j * n, l * n, n, n) = d.pair_hessian.middleCols(p * n, n);
    h.block(l * n, j * n, n, n) = d.pair_hessian.middleCols(p * n, n).transpose();
  }
  h.block(0, s, n, m) = d.cross_hessian;
  for (size_t q = 0; q < c.control_blocks.size(); ++q)
    h.block(c.control_blocks[q] * n, s, n, m) = d.block_cross_hessian.middleCols(q * m, m);
  h.block(s, 0, m, s) = h.block(0, s, s, m).transpose();
  h.bottomRightCorner(m, m) = d.control_hessian;
}

// time: of the window (a cost that depends on the step reads it).
inline void CheckAgainstDifferences(const WindowCost& cost, int n, int m, int k, std::mt19937& rng,
                                    double time = 0.0) {
  for (int sample = 0; sample < 3; ++sample) {
    WindowBuffer w(n, k);
    w.storage = RandomMatrix(rng, n, k + 1);
    const Vector u0 = RandomVector(rng, m);
    const int s = n * (k + 1);
    Vector z0(s + m);
    for (int j = 0; j <= k; ++j) z0.segment(j * n, n) = w.block(j);
    z0.tail(m) = u0;
    const auto at = [&](const Vector& z, WindowBuffer& ww, Vector& uu) {
      ww = w;
      for (int j = 0; j <= k; ++j) ww.block(j) = z.segment(j * n, n);
      uu = z.tail(m);
    };
    const std::function<double(const Vector&)> value = [&](const Vector& z) {
      WindowBuffer ww = w;
      Vector uu;
      at(z, ww, uu);
      return cost.Value(ww.view(time), uu, nullptr);
    };
    const VectorFunction grad = [&](const Vector& z) {
      WindowBuffer ww = w;
      Vector uu, g;
      Matrix h;
      at(z, ww, uu);
      FullDerivatives(cost, ww, uu, n, m, k, g, h, time);
      return g;
    };
    Vector g;
    Matrix h;
    FullDerivatives(cost, w, u0, n, m, k, g, h, time);
    const DerivativeError eg = CheckGradient(value, z0, g, kStep);
    INFO("gradient max_rel " << eg.max_rel << " at " << eg.col);
    CHECK(eg.max_rel < kTolerance);
    const DerivativeError eh = CheckJacobian(grad, z0, h, kStep);
    INFO("Hessian max_rel " << eh.max_rel << " at (" << eh.row << "," << eh.col << ")");
    CHECK(eh.max_rel < kTolerance);
  }
}

}  // namespace test
}  // namespace ddpd
