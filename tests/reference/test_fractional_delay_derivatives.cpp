// SPDX-License-Identifier: BSD-3-Clause
// Delays between window slots (models/delay_interpolation.hpp) for the built-in Euler models:
// the interpolation stencils against the polynomials they must reproduce, the interpolated
// Euler map of the CSTR (f_z and lambda . f_zz, linear and cubic) against central differences
// of the map itself, a whole delay given in steps against today's k-step model bit for bit, and
// the quadratic cost's fractional history window (continuous in the delay, derivatives exact).
//
// Hessian contractions are checked as the Jacobian of z -> f_z(z)^T lambda, whose analytic
// Jacobian is lambda . f_zz; f_z itself is checked against f, so the chain ends at the function.

#include <catch2/catch.hpp>
#include <cmath>

#include "test_helpers.hpp"

namespace ddpd {
namespace test {
namespace {

// The CSTR's sampling box of test_model_derivatives.cpp: temperatures in [-0.2, 0.3] keep the
// Arrhenius factor below ~26, so no term dwarfs the others.
Vector RandomCstrState(std::mt19937& rng) {
  std::uniform_real_distribution<double> conc(-0.3, 0.3), temp(-0.2, 0.3);
  Vector x(4);
  x << conc(rng), temp(rng), conc(rng), temp(rng);
  return x;
}

// Step and bound as for the whole-delay Euler map (test_model_derivatives.cpp): at h = 1e-6 the
// central difference errs by ~1e-10 relative to the largest entry (|F'''| <~ 1e5), one order
// more for the Hessian. The interpolation adds only constant weights of magnitude <= 1 (the
// cubic's outer ones <= 2/27), which scale F's derivatives and do not change that budget. 100x
// margin: 1e-8.
constexpr double kStep = 1e-6;
constexpr double kNonlinearTolerance = 1e-8;

double Sum(const DelayStencil& s, const std::function<double(double)>& g) {
  double sum = 0;
  for (size_t j = 0; j < s.lags.size(); ++j) sum += s.weights[j] * g(s.lags[j]);
  return sum;
}

TEST_CASE("delay stencils reproduce the polynomials they should and meet the slots at the ends",
          "[delay][stencil]") {
  const auto affine = [](double lag) { return 0.7 - 1.9 * lag; };
  const auto quadratic = [](double lag) { return 0.3 + 0.5 * lag - 0.25 * lag * lag; };
  for (const double s : {0.4, 0.999, 1.3, 10.4, 57.01}) {
    INFO("delay " << s << " steps");
    const DelayStencil lin = FractionalDelayStencil(s, DelayInterpolation::kLinear);
    const DelayStencil cub = FractionalDelayStencil(s, DelayInterpolation::kCubic);
    const int l = static_cast<int>(std::floor(s));
    CHECK(lin.lags == std::vector<int>{l, l + 1});
    CHECK(lin.window == l + 1);
    CHECK(FractionalDelayWindow(s, DelayInterpolation::kLinear) == l + 1);
    CHECK(cub.window == l + 2);
    CHECK(FractionalDelayWindow(s, DelayInterpolation::kCubic) == l + 2);
    CHECK(cub.lags ==
          (l == 0 ? std::vector<int>{0, 1, 2} : std::vector<int>{l - 1, l, l + 1, l + 2}));
    // O(1) values of a few O(1) terms (lags up to 59 times coefficients <= 2, squared for the
    // quadratic: terms up to ~900): rounding 1e-12 absolute at most.
    CHECK(Sum(lin, [](double) { return 1.0; }) == Approx(1.0).epsilon(1e-15));
    CHECK(Sum(cub, [](double) { return 1.0; }) == Approx(1.0).epsilon(1e-14));
    CHECK(Sum(lin, affine) == Approx(affine(s)).margin(1e-12));
    CHECK(Sum(cub, affine) == Approx(affine(s)).margin(1e-12));
    // Catmull-Rom slopes are exact for a quadratic, so the Hermite cubic is too; at l = 0 the
    // one-sided slope is exact only for affine data.
    if (l > 0) CHECK(Sum(cub, quadratic) == Approx(quadratic(s)).margin(1e-10));
  }
  // Near the slots the stencils tend to the slot itself (continuity of J in the delay): within
  // the fraction 1e-7 away, times weights' slopes of at most 1.5.
  for (const DelayInterpolation interpolation :
       {DelayInterpolation::kLinear, DelayInterpolation::kCubic})
    for (const int l : {0, 1, 7}) {
      INFO("l " << l << (interpolation == DelayInterpolation::kCubic ? " cubic" : " linear"));
      const DelayStencil after = FractionalDelayStencil(l + 1e-7, interpolation);
      const DelayStencil before = FractionalDelayStencil(l + 1 - 1e-7, interpolation);
      for (size_t j = 0; j < after.lags.size(); ++j)
        CHECK(after.weights[j] == Approx(after.lags[j] == l ? 1.0 : 0.0).margin(2e-7));
      for (size_t j = 0; j < before.lags.size(); ++j)
        CHECK(before.weights[j] == Approx(before.lags[j] == l + 1 ? 1.0 : 0.0).margin(2e-7));
    }
  CHECK_THROWS(FractionalDelayStencil(3.0, DelayInterpolation::kLinear));
  CHECK_THROWS(FractionalDelayStencil(-0.5, DelayInterpolation::kLinear));
  CHECK_THROWS(FractionalDelayStencil(NAN, DelayInterpolation::kCubic));
}

struct FractionalCase {
  double steps;
  DelayInterpolation interpolation;
  int window;
  std::vector<int> active;
};

TEST_CASE("EulerDiscretization of the CSTR with a fractional delay: Next, f_z and lambda . f_zz",
          "[model][euler][delay]") {
  using I = DelayInterpolation;
  const FractionalCase c = GENERATE(
      FractionalCase{0.4, I::kLinear, 1, {0, 1}}, FractionalCase{10.4, I::kLinear, 11, {0, 10, 11}},
      FractionalCase{0.4, I::kCubic, 2, {0, 1, 2}}, FractionalCase{1.3, I::kCubic, 3, {0, 1, 2, 3}},
      FractionalCase{10.4, I::kCubic, 12, {0, 9, 10, 11, 12}});
  const double dt = 0.05;
  const EulerDiscretization f(std::make_shared<TwoStageCstr>(), dt, c.steps, c.interpolation);
  const int n = 4, m = 2, k = c.window, A = static_cast<int>(c.active.size());
  INFO("delay " << c.steps << " steps, " << (c.interpolation == I::kCubic ? "cubic" : "linear"));
  REQUIRE(f.fractional());
  REQUIRE(f.num_delays() == k);
  REQUIRE(f.active_blocks() == c.active);
  REQUIRE(f.stacked_dim() == A * n + m);
  const DelayStencil stencil = FractionalDelayStencil(c.steps, c.interpolation);
  auto scratch = f.CreateScratch();
  std::mt19937 rng(31 + static_cast<int>(10 * c.steps) + static_cast<int>(c.interpolation));
  std::uniform_real_distribution<double> control(-1.0, 2.0);

  for (int sample = 0; sample < 6; ++sample) {
    WindowBuffer window(n, k);
    for (int j = 0; j <= k; ++j) window.block(j) = RandomCstrState(rng);
    Vector z(A * n + m);
    for (int a = 0; a < A; ++a) z.segment(a * n, n) = window.block(c.active[a]);
    z[A * n] = control(rng);
    z[A * n + 1] = control(rng);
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

    // Next is x + dt F(x, sum_j c_j x_{i-j}, u), the combination formed here independently.
    {
      const WindowBuffer w = load(z);
      Vector delayed = Vector::Zero(n), rhs(n), actual(n);
      for (size_t j = 0; j < stencil.lags.size(); ++j)
        delayed += stencil.weights[j] * w.block(stencil.lags[j]);
      TwoStageCstr().Rhs(w.block(0), delayed, z.tail(m), rhs);
      const Vector expected = w.block(0) + dt * rhs;
      f.Next(w.view(), z.tail(m), actual, scratch.get());
      // The same operations in the same order: equal up to one rounding per entry.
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
    // Exactly symmetric: the lower triangle is a copy of the upper one.
    CHECK((H - H.transpose()).cwiseAbs().maxCoeff() == 0.0);

    // A null scratch (a temporary one is made) gives the same bits.
    {
      const WindowBuffer w = load(z);
      Matrix J(n, A * n + m), J_null(n, A * n + m), H_null(A * n + m, A * n + m);
      Vector x_next(n), x_null(n);
      f.Jacobian(w.view(), z.tail(m), J, scratch.get());
      f.Jacobian(w.view(), z.tail(m), J_null, nullptr);
      f.HessianContraction(w.view(), z.tail(m), lambda, H_null, nullptr);
      f.Next(w.view(), z.tail(m), x_next, scratch.get());
      f.Next(w.view(), z.tail(m), x_null, nullptr);
      CHECK(J_null == J);
      CHECK(H_null == H);
      CHECK(x_null == x_next);
    }

    // Blocks outside the active ones really are not read.
    {
      WindowBuffer w = load(z);
      Vector before(n), after(n);
      f.Next(w.view(), z.tail(m), before, scratch.get());
      for (int j = 1; j <= k; ++j)
        if (std::find(c.active.begin(), c.active.end(), j) == c.active.end())
          w.block(j).array() += 0.1;
      f.Next(w.view(), z.tail(m), after, scratch.get());
      CHECK((after - before).cwiseAbs().maxCoeff() == 0.0);
    }
  }
}

TEST_CASE("EulerDiscretization: a whole delay given in steps is the k-step model, bit for bit",
          "[model][euler][delay]") {
  const double dt = 0.05;
  // 0.5 / 0.05 = 10 exactly; 0.3 / 0.1 = 2.9999999999999996 is whole within the tolerance.
  struct WholeCase {
    double steps;
    int k;
  };
  const WholeCase c = GENERATE(WholeCase{0.0, 0}, WholeCase{0.5 / 0.05, 10},
                               WholeCase{0.3 / 0.1, 3}, WholeCase{0.55 / 0.05, 11});
  const DelayInterpolation interpolation =
      GENERATE(DelayInterpolation::kLinear, DelayInterpolation::kCubic);
  INFO("steps " << c.steps);
  const auto cstr = std::make_shared<TwoStageCstr>();
  const EulerDiscretization whole(cstr, dt, c.k);
  const EulerDiscretization given(cstr, dt, c.steps, interpolation);
  CHECK_FALSE(given.fractional());
  REQUIRE(given.num_delays() == c.k);
  REQUIRE(given.active_blocks() == whole.active_blocks());
  std::mt19937 rng(3 + c.k);
  const int n = 4, m = 2, size = whole.stacked_dim();
  WindowBuffer w(n, c.k);
  for (int j = 0; j <= c.k; ++j) w.block(j) = RandomCstrState(rng);
  const Vector u = RandomVector(rng, m), lambda = RandomVector(rng, n);
  Vector a(n), b(n);
  Matrix Ja(n, size), Jb(n, size), Ha(size, size), Hb(size, size);
  whole.Next(w.view(), u, a, nullptr);
  given.Next(w.view(), u, b, nullptr);
  whole.Jacobian(w.view(), u, Ja, nullptr);
  given.Jacobian(w.view(), u, Jb, nullptr);
  whole.HessianContraction(w.view(), u, lambda, Ha, nullptr);
  given.HessianContraction(w.view(), u, lambda, Hb, nullptr);
  CHECK(a == b);
  CHECK(Ja == Jb);
  CHECK(Ha == Hb);
}

TEST_CASE("QuadraticWindowCost over a fractional history: theta on the partial block, exact",
          "[cost][delay]") {
  const bool diagonal = GENERATE(false, true);
  const bool terminal = GENERATE(false, true);
  const int n = 3, l = 2, k = 4, m = terminal ? 0 : 2, blocks = k + 1;  // k: a cubic window
  const double theta = 0.37;
  std::mt19937 rng(11 + (diagonal ? 1 : 0) + (terminal ? 2 : 0));
  const Matrix full = RandomSpd(rng, n, 0.3);
  const Matrix P = diagonal ? Matrix(full.diagonal().asDiagonal()) : full;
  const Matrix R = terminal ? Matrix(0, 0) : RandomSpd(rng, m, 0.3);
  const Vector target = RandomVector(rng, n);
  const QuadraticWindowCost cost(P, R, target, CostWindow::kHistory, k, l + theta);
  // The whole-delay costs of the slots on either side, over the same (longer) window.
  const QuadraticWindowCost lower(P, R, target, CostWindow::kHistory, l);
  const QuadraticWindowCost upper(P, R, target, CostWindow::kHistory, l + 1);
  for (int j = 0; j < blocks; ++j) CHECK(cost.HasStateHessianBlock(j) == (j <= l + 1));
  CHECK_THROWS(QuadraticWindowCost(P, R, target, CostWindow::kHistory, 2, 2.5));  // no room
  CHECK_THROWS(QuadraticWindowCost(P, R, target, CostWindow::kHistory, 4, 2.0));  // whole

  const int size = blocks * n + m;
  auto load = [&](const Vector& z, int window) {
    WindowBuffer w(n, window);
    for (int j = 0; j <= window; ++j) w.block(j) = z.segment(j * n, n);
    return w;
  };
  auto value = [&](const Vector& z) {
    const WindowBuffer w = load(z, k);
    return cost.Value(w.view(), z.tail(m), nullptr);
  };
  CostDerivatives out;
  auto derivatives = [&](const Vector& z) {
    const WindowBuffer w = load(z, k);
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
    // Linear in theta between the two whole-delay costs: J is continuous in the delay. O(10)
    // sums of O(1) terms: a few eps relative.
    const double lo = lower.Value(load(z, l).view(), z.tail(m), nullptr);
    const double hi = upper.Value(load(z, l + 1).view(), z.tail(m), nullptr);
    CHECK(value(z) == Approx((1 - theta) * lo + theta * hi).epsilon(1e-13));

    // Quadratic: central differences exact up to rounding, eps |L| / h ~ 1e-14 at h = 0.1; 100x.
    const Vector grad = derivatives(z);
    const DerivativeError eg = CheckGradient(value, z, grad, 0.1);
    INFO("gradient: max_abs " << eg.max_abs << " at column " << eg.col);
    CHECK(eg.max_abs < 1e-12);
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
    CHECK(eh.max_abs < 1e-12);
  }
}

}  // namespace
}  // namespace test
}  // namespace ddpd
