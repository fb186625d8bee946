// SPDX-License-Identifier: BSD-3-Clause
// Every analytic model derivative against central differences of the function it differentiates:
// TwoStageCstr (F_y and lambda . F_yy over y = (x, x_delayed, u)), EulerDiscretization (f_z and
// lambda . f_zz over z = (x^{a_0}, ..., x^{a_{A-1}}, u) for k = 0, 1, 5), LinearDelayedDynamics
// (with an inactive zero lag) and QuadraticWindowCost (Value vs Derivatives).
//
// Hessian contractions are checked as the Jacobian of z -> f_z(z)^T lambda, whose analytic
// Jacobian is lambda . f_zz; f_z itself is checked against f, so the chain ends at the function.

#include <catch2/catch.hpp>

#include "test_helpers.hpp"

namespace ddpd {
namespace test {
namespace {

// Sampling box for the CSTR. Temperatures (x2, x4) stay in [-0.2, 0.3]: the Arrhenius factor
// exp(25 T / (T + 2)) is then at most exp(3.26) ~ 26, so no term dwarfs the others.
Vector RandomCstrPoint(std::mt19937& rng) {
  Vector y(10);
  std::uniform_real_distribution<double> conc(-0.3, 0.3), temp(-0.2, 0.3), u(-1.0, 2.0);
  for (int block = 0; block < 2; ++block) {  // x then x_delayed
    y[4 * block + 0] = conc(rng);
    y[4 * block + 1] = temp(rng);
    y[4 * block + 2] = conc(rng);
    y[4 * block + 3] = temp(rng);
  }
  y[8] = u(rng);
  y[9] = u(rng);
  return y;
}

// Step for every nonlinear model below. With the Arrhenius term the scales are |F| <~ 20,
// |F'| <~ 300, |F'''| <~ 1e5 (each T-derivative brings a factor 50/(T+2)^2 <~ 15), so at
// h = 1e-6 the central difference errs by h^2/6 |F'''| + eps |F|/h ~ 2e-8 absolute, ~1e-10
// relative to the largest entry; one order more for the Hessian (a derivative higher).
constexpr double kStep = 1e-6;
// Normwise relative bound for the nonlinear checks: 100x the error budget above (measured:
// <= 2e-10); a slip of 1e-8 of the largest entry (~3e-6 absolute) anywhere is still caught.
constexpr double kNonlinearTolerance = 1e-8;

TEST_CASE("derivative checker reports errors it should and only those", "[checker]") {
  // f(z) = (sin z0 * z1, z0^3): smooth, every derivative known in closed form.
  const VectorFunction f = [](const Vector& z) {
    Vector out(2);
    out << std::sin(z[0]) * z[1], z[0] * z[0] * z[0];
    return out;
  };
  Vector z(2);
  z << 0.7, -1.3;
  Matrix jac(2, 2);
  jac << std::cos(z[0]) * z[1], std::sin(z[0]), 3 * z[0] * z[0], 0.0;
  const DerivativeError good = CheckJacobian(f, z, jac, kStep);
  INFO("exact Jacobian: max_abs " << good.max_abs << ", max_rel " << good.max_rel);
  // Same error budget as the models: |f'''| <~ 6, so ~1e-10 absolute.
  CHECK(good.max_rel < 1e-9);

  Matrix wrong = jac;
  wrong(1, 0) *= 1.0 + 1e-4;  // a 1e-4 relative slip in one entry
  const DerivativeError bad = CheckJacobian(f, z, wrong, kStep);
  INFO("perturbed Jacobian: max_abs " << bad.max_abs << " at (" << bad.row << "," << bad.col
                                      << ")");
  CHECK(bad.row == 1);
  CHECK(bad.col == 0);
  // The slip is 1e-4 * 3 z0^2 = 1.47e-4; the finite-difference error is ~1e-10 of that.
  CHECK(bad.max_abs == Approx(1e-4 * 3 * z[0] * z[0]).epsilon(1e-5));

  // A shape mismatch is a failure, not a silent pass.
  CHECK(CheckJacobian(f, z, Matrix::Zero(2, 3), kStep).max_rel == INFINITY);
}

TEST_CASE("TwoStageCstr: RhsJacobian and RhsHessianContraction match central differences",
          "[model][cstr]") {
  const TwoStageCstr cstr;
  std::mt19937 rng(20240611);
  const int n = 4, m = 2, size = 2 * n + m;
  auto split = [&](const Vector& y) {
    return std::make_tuple(Vector(y.head(n)), Vector(y.segment(n, n)), Vector(y.tail(m)));
  };
  const VectorFunction rhs = [&](const Vector& y) {
    auto [x, xd, u] = split(y);
    Vector out(n);
    cstr.Rhs(x, xd, u, out);
    return out;
  };
  auto jacobian = [&](const Vector& y) {
    auto [x, xd, u] = split(y);
    Matrix J(n, size);
    cstr.RhsJacobian(x, xd, u, J);
    return J;
  };

  for (int sample = 0; sample < 8; ++sample) {
    const Vector y = RandomCstrPoint(rng);
    const Vector lambda = RandomVector(rng, n);
    INFO("sample " << sample << ", y = " << y.transpose() << ", lambda = " << lambda.transpose());

    const DerivativeError ej = CheckJacobian(rhs, y, jacobian(y), kStep);
    INFO("Jacobian: max_abs " << ej.max_abs << " at (" << ej.row << "," << ej.col << "), max_rel "
                              << ej.max_rel);
    CHECK(ej.max_rel < kNonlinearTolerance);

    auto [x, xd, u] = split(y);
    Matrix H(size, size);
    H.setConstant(NAN);  // every entry must be written
    cstr.RhsHessianContraction(x, xd, u, lambda, H);
    const VectorFunction contracted = [&](const Vector& z) {
      return Vector(jacobian(z).transpose() * lambda);
    };
    const DerivativeError eh = CheckJacobian(contracted, y, H, kStep);
    INFO("Hessian: max_abs " << eh.max_abs << " at (" << eh.row << "," << eh.col << "), max_rel "
                             << eh.max_rel);
    CHECK(eh.max_rel < kNonlinearTolerance);
    // Symmetry is exact: each off-diagonal pair is assigned from the same expression.
    CHECK((H - H.transpose()).cwiseAbs().maxCoeff() == 0.0);
  }
}

// Stacked z of an Euler-discretised CSTR window: active blocks then u.
struct EulerCase {
  int k;
  std::vector<int> active;
};

TEST_CASE("EulerDiscretization of the CSTR: Jacobian and HessianContraction over stacked z",
          "[model][euler]") {
  const EulerCase c = GENERATE(EulerCase{0, {0}}, EulerCase{1, {0, 1}}, EulerCase{5, {0, 5}});
  const double dt = 0.05;
  const EulerDiscretization f(std::make_shared<TwoStageCstr>(), dt, c.k);
  const int n = 4, m = 2, A = static_cast<int>(c.active.size());
  INFO("delay_steps k = " << c.k);
  REQUIRE(f.active_blocks() == c.active);
  REQUIRE(f.stacked_dim() == A * n + m);
  auto scratch = f.CreateScratch();
  std::mt19937 rng(7 + c.k);

  for (int sample = 0; sample < 6; ++sample) {
    // A full window: active blocks from z, the others random (must not matter).
    WindowBuffer window(n, c.k);
    for (int j = 0; j <= c.k; ++j) window.block(j) = RandomCstrPoint(rng).head(n);
    Vector z(A * n + m);
    for (int a = 0; a < A; ++a) z.segment(a * n, n) = window.block(c.active[a]);
    z.tail(m) = RandomCstrPoint(rng).tail(m);
    const Vector lambda = RandomVector(rng, n);
    INFO("sample " << sample << ", z = " << z.transpose());

    auto load = [&](const Vector& y) {
      WindowBuffer w = window;
      for (int a = 0; a < A; ++a) w.block(c.active[a]) = y.segment(a * n, n);
      return w;
    };
    const VectorFunction next = [&](const Vector& y) {
      const WindowBuffer w = load(y);
      Vector out(n);
      f.Next(w.view(), y.tail(m), out, scratch.get());
      return out;
    };
    auto jacobian = [&](const Vector& y) {
      const WindowBuffer w = load(y);
      Matrix J(n, A * n + m);
      J.setConstant(NAN);  // every entry must be written
      f.Jacobian(w.view(), y.tail(m), J, scratch.get());
      return J;
    };

    // Next is x + dt F(x, x_{i-k}, u), evaluated independently here.
    {
      const WindowBuffer w = load(z);
      Vector rhs(n), expected(n), actual(n);
      TwoStageCstr().Rhs(w.block(0), w.block(c.k), z.tail(m), rhs);
      expected = w.block(0) + dt * rhs;
      f.Next(w.view(), z.tail(m), actual, scratch.get());
      // Same operations in the same order: equal up to one rounding per entry.
      CHECK((actual - expected).cwiseAbs().maxCoeff() <= 1e-15);
    }

    const DerivativeError ej = CheckJacobian(next, z, jacobian(z), kStep);
    INFO("Jacobian: max_abs " << ej.max_abs << " at (" << ej.row << "," << ej.col << "), max_rel "
                              << ej.max_rel);
    CHECK(ej.max_rel < kNonlinearTolerance);

    Matrix H(A * n + m, A * n + m);
    H.setConstant(NAN);  // every entry must be written
    {
      const WindowBuffer w = load(z);
      f.HessianContraction(w.view(), z.tail(m), lambda, H, scratch.get());
    }
    const VectorFunction contracted = [&](const Vector& y) {
      return Vector(jacobian(y).transpose() * lambda);
    };
    const DerivativeError eh = CheckJacobian(contracted, z, H, kStep);
    INFO("Hessian: max_abs " << eh.max_abs << " at (" << eh.row << "," << eh.col << "), max_rel "
                             << eh.max_rel);
    CHECK(eh.max_rel < kNonlinearTolerance);
    // Symmetry: the k = 0 fold P^T H P is symmetric by construction when H is, term by term.
    CHECK((H - H.transpose()).cwiseAbs().maxCoeff() == 0.0);

    // A null scratch is allowed (delayed_dynamics.hpp: a temporary one is made): same bits.
    {
      const WindowBuffer w = load(z);
      Matrix J(n, A * n + m), J_null(n, A * n + m), H_null(A * n + m, A * n + m);
      f.Jacobian(w.view(), z.tail(m), J, scratch.get());
      f.Jacobian(w.view(), z.tail(m), J_null, nullptr);
      f.HessianContraction(w.view(), z.tail(m), lambda, H_null, nullptr);
      CHECK(J_null == J);
      CHECK(H_null == H);
    }

    // Inactive blocks really are inactive: changing them changes nothing, bit for bit.
    if (c.k > 1) {
      WindowBuffer w = load(z);
      Vector before(n), after(n);
      f.Next(w.view(), z.tail(m), before, scratch.get());
      for (int j = 1; j < c.k; ++j) w.block(j).array() += 0.1;
      f.Next(w.view(), z.tail(m), after, scratch.get());
      CHECK((after - before).cwiseAbs().maxCoeff() == 0.0);
    }
  }
}

TEST_CASE("LinearDelayedDynamics: zero lags are inactive, Jacobian exact, Hessian zero",
          "[model][linear]") {
  struct LinearCase {
    std::vector<int> zero_lags;
    std::vector<int> active;
  };
  // k = 3: a zero A_1 in the middle; a zero A_0 (pure delay, block 0 inactive).
  const LinearCase c = GENERATE(LinearCase{{1}, {0, 2, 3}}, LinearCase{{0, 2}, {1, 3}});
  const int n = 3, m = 2, k = 3;
  std::mt19937 rng(99);
  std::vector<Matrix> lags;
  for (int j = 0; j <= k; ++j) {
    Matrix a = RandomMatrix(rng, n, n);
    if (std::find(c.zero_lags.begin(), c.zero_lags.end(), j) != c.zero_lags.end()) a.setZero();
    lags.push_back(a);
  }
  const Matrix B = RandomMatrix(rng, n, m);
  const Vector offset = RandomVector(rng, n);
  const LinearDelayedDynamics f(lags, B, offset);
  const int A = static_cast<int>(c.active.size());
  REQUIRE(f.num_delays() == k);
  REQUIRE(f.active_blocks() == c.active);
  REQUIRE(f.stacked_dim() == A * n + m);

  WindowBuffer window(n, k);
  window.storage = RandomMatrix(rng, n, k + 1);
  const Vector u = RandomVector(rng, m);
  Vector z(A * n + m);
  for (int a = 0; a < A; ++a) z.segment(a * n, n) = window.block(c.active[a]);
  z.tail(m) = u;

  // Next against sum_j A_j x_{i-j} + B u + c written out here (all lags, zero ones included).
  Vector expected = B * u + offset, actual(n);
  for (int j = 0; j <= k; ++j) expected += lags[j] * window.block(j);
  f.Next(window.view(), u, actual, nullptr);
  // O(1) entries summed over k + 2 products in a different order: a few eps.
  CHECK((actual - expected).cwiseAbs().maxCoeff() < 1e-14);

  const VectorFunction next = [&](const Vector& y) {
    WindowBuffer w = window;
    for (int a = 0; a < A; ++a) w.block(c.active[a]) = y.segment(a * n, n);
    Vector out(n);
    f.Next(w.view(), y.tail(m), out, nullptr);
    return out;
  };
  Matrix J(n, A * n + m);
  J.setConstant(NAN);
  f.Jacobian(window.view(), u, J, nullptr);
  // f is affine, so the central difference has no truncation error; a large step (h = 0.5)
  // keeps the rounding error eps |f| / h at ~1e-15.
  const DerivativeError ej = CheckJacobian(next, z, J, 0.5);
  INFO("Jacobian: max_abs " << ej.max_abs << " at (" << ej.row << "," << ej.col << ")");
  CHECK(ej.max_abs < 1e-13);  // ~100x the rounding estimate above
  // The Jacobian blocks are the A_j of the active lags, exactly.
  for (int a = 0; a < A; ++a) CHECK(J.middleCols(a * n, n) == lags[c.active[a]]);
  CHECK(J.rightCols(m) == B);

  // Perturbing an inactive block leaves the next state bit-identical.
  for (int j : c.zero_lags) {
    WindowBuffer w = window;
    w.block(j).array() += 1.0;
    Vector moved(n);
    f.Next(w.view(), u, moved, nullptr);
    CHECK((moved - actual).cwiseAbs().maxCoeff() == 0.0);
  }

  Matrix H(A * n + m, A * n + m);
  H.setConstant(NAN);
  f.HessianContraction(window.view(), u, RandomVector(rng, n), H, nullptr);
  CHECK(H.cwiseAbs().maxCoeff() == 0.0);  // exactly zero, every entry written
}

TEST_CASE("QuadraticWindowCost: Derivatives match central differences of Value", "[cost]") {
  const CostWindow window = GENERATE(CostWindow::kHistory, CostWindow::kCurrent);
  const bool terminal = GENERATE(false, true);
  // A diagonal P takes the cost's O(n) path, a full one the general path.
  const bool diagonal = GENERATE(false, true);
  const int n = 3, k = 3, m = terminal ? 0 : 2, blocks = k + 1;
  const int last = window == CostWindow::kHistory ? k : 0;  // last block the cost sums over
  INFO((window == CostWindow::kHistory ? "history" : "current")
       << " window, " << (terminal ? "terminal" : "stage")
       << (diagonal ? ", diagonal P" : ", full P"));
  std::mt19937 rng(5 + 2 * static_cast<int>(window) + (terminal ? 1 : 0));
  const Matrix full = RandomSpd(rng, n, 0.3);  // non-diagonal, symmetric
  const Matrix P = diagonal ? Matrix(full.diagonal().asDiagonal()) : full;
  const Matrix R = terminal ? Matrix(0, 0) : RandomSpd(rng, m, 0.3);
  const Vector target = RandomVector(rng, n);
  const QuadraticWindowCost cost(P, R, target, window, k);
  for (int j = 0; j < blocks; ++j) CHECK(cost.HasStateHessianBlock(j) == (j <= last));

  // z = (x^0, ..., x^k, u): every block, so that the blocks the cost ignores are checked too.
  const int size = blocks * n + m;
  auto load = [&](const Vector& z) {
    WindowBuffer w(n, k);
    for (int j = 0; j < blocks; ++j) w.block(j) = z.segment(j * n, n);
    return w;
  };
  auto value = [&](const Vector& z) {
    const WindowBuffer w = load(z);
    return cost.Value(w.view(), z.tail(m), nullptr);
  };
  CostDerivatives out;
  auto derivatives = [&](const Vector& z) {
    const WindowBuffer w = load(z);
    // A workspace full of NaN: whatever Derivatives leaves unwritten must be what the solver
    // never reads (the u part of a terminal cost, blocks without HasStateHessianBlock).
    out.Resize(n, 2, blocks);
    for (Matrix* a :
         {&out.state_gradient, &out.state_hessian, &out.cross_hessian, &out.control_hessian})
      a->setConstant(NAN);
    out.control_gradient.setConstant(NAN);
    cost.Derivatives(w.view(), z.tail(m), out, nullptr);
    Vector grad(size);
    for (int j = 0; j < blocks; ++j) grad.segment(j * n, n) = out.state_gradient.col(j);
    grad.tail(m) = out.control_gradient.head(m);
    return grad;
  };

  for (int sample = 0; sample < 4; ++sample) {
    const Vector z = RandomVector(rng, size, -2.0, 2.0);
    INFO("sample " << sample);

    // Value written out here: 1/2 sum_{j<=last} (x^j - x*)^T P (x^j - x*) + 1/2 u^T R u.
    double expected = 0;
    for (int j = 0; j <= last; ++j) {
      const Vector e = z.segment(j * n, n) - target;
      expected += 0.5 * e.dot(P * e);
    }
    if (m > 0) expected += 0.5 * z.tail(m).dot(R * z.tail(m));
    // O(10) sum of O(1) terms: a few eps relative.
    CHECK(value(z) == Approx(expected).epsilon(1e-14));

    // Quadratic: the central difference is exact up to rounding, eps |L| / h ~ 1e-14 at h = 0.1.
    const Vector grad = derivatives(z);
    const DerivativeError eg = CheckGradient(value, z, grad, 0.1);
    INFO("gradient: max_abs " << eg.max_abs << " at column " << eg.col);
    CHECK(eg.max_abs < 1e-12);  // 100x the rounding estimate

    // Hessian: the gradient is affine, so its central difference is exact up to rounding too.
    Matrix hess = Matrix::Zero(size, size);
    for (int j = 0; j < blocks; ++j)
      if (cost.HasStateHessianBlock(j))
        hess.block(j * n, j * n, n, n) = out.state_hessian.middleCols(j * n, n);
    if (m > 0) {
      hess.block(0, blocks * n, n, m) = out.cross_hessian;
      hess.block(blocks * n, 0, m, n) = out.cross_hessian.transpose();
      hess.bottomRightCorner(m, m) = out.control_hessian;
    }
    const DerivativeError eh = CheckJacobian(derivatives, z, hess, 0.1);
    INFO("Hessian: max_abs " << eh.max_abs << " at (" << eh.row << "," << eh.col << ")");
    CHECK(eh.max_abs < 1e-12);  // 100x the rounding estimate eps |grad| / h
  }
}

}  // namespace
}  // namespace test
}  // namespace ddpd
