// SPDX-License-Identifier: BSD-3-Clause
// ExpressionDynamics and ExpressionCost: every derivative against central differences of the
// function it differentiates (f_z against Next, lambda . f_zz against z -> f_z(z)^T lambda,
// cost gradient against Value, cost Hessian against the gradient), for discrete, ode euler and
// ode rk4 models including two distinct delays on different states; and the compiled models
// against the library's own: the CSTR written as an ode against EulerDiscretization(TwoStageCstr)
// and the linear example against LinearDelayedDynamics.

#include <catch2/catch.hpp>

#include "expression_models.hpp"
#include "test_helpers.hpp"

namespace ddpd {
namespace test {
namespace {

using expr::ModelSpec;

// Window storage and z <-> window for a model: z = (x^{a_0}, ..., x^{a_{A-1}}, u).
struct Point {
  WindowBuffer window;
  Vector u;
  Point(const DelayedDynamics& f, std::mt19937& rng, double lo, double hi)
      : window(f.state_dim(), f.num_delays()) {
    window.storage = RandomMatrix(rng, f.state_dim(), f.num_delays() + 1, lo, hi);
    u = RandomVector(rng, f.control_dim(), lo, hi);
  }
  Vector Stacked(const DelayedDynamics& f) const {
    const int n = f.state_dim();
    Vector z(f.stacked_dim());
    for (int a = 0; a < f.num_active(); ++a)
      z.segment(a * n, n) = window.block(f.active_blocks()[a]);
    z.tail(f.control_dim()) = u;
    return z;
  }
  void Set(const DelayedDynamics& f, const Vector& z) {
    const int n = f.state_dim();
    for (int a = 0; a < f.num_active(); ++a)
      window.block(f.active_blocks()[a]) = z.segment(a * n, n);
    u = z.tail(f.control_dim());
  }
};

// Central differences of f (h = 1e-6) on the model's own scale: |f| ~ 1..10, |f'''| ~ 10..100
// on the sampling boxes below, so the difference errs by ~h^2/6 |f'''| + eps |f| / h ~ 1e-10
// absolute; 1e-7 normwise relative is 1000x that and still catches any wrong term (a missing
// chain-rule factor is an O(1) relative error).
constexpr double kStep = 1e-6;
constexpr double kTolerance = 1e-7;

void CheckModelDerivatives(const expr::ExpressionDynamics& f, double t, std::uint32_t seed,
                           double lo, double hi) {
  std::mt19937 rng(seed);
  auto scratch = f.CreateScratch();
  const int n = f.state_dim(), size = f.stacked_dim();
  for (int sample = 0; sample < 3; ++sample) {
    Point p(f, rng, lo, hi);
    const Vector lambda = RandomVector(rng, n);
    const Vector z0 = p.Stacked(f);
    const VectorFunction next = [&](const Vector& z) {
      Point q = p;
      q.Set(f, z);
      Vector out(n);
      f.NextAt(q.window.view(), q.u, t, out, scratch.get());
      return out;
    };
    const VectorFunction jacobian_t_lambda = [&](const Vector& z) {
      Point q = p;
      q.Set(f, z);
      Matrix jac(n, size);
      f.JacobianAt(q.window.view(), q.u, t, jac, scratch.get());
      return Vector(jac.transpose() * lambda);
    };
    Matrix jac(n, size), hess(size, size);
    f.JacobianAt(p.window.view(), p.u, t, jac, scratch.get());
    f.HessianContractionAt(p.window.view(), p.u, t, lambda, hess, scratch.get());
    const DerivativeError ej = CheckJacobian(next, z0, jac, kStep);
    INFO("sample " << sample << ": Jacobian max_abs " << ej.max_abs << " at (" << ej.row << ","
                   << ej.col << "), max_rel " << ej.max_rel);
    CHECK(ej.max_rel < kTolerance);
    const DerivativeError eh = CheckJacobian(jacobian_t_lambda, z0, hess, kStep);
    INFO("sample " << sample << ": Hessian max_abs " << eh.max_abs << " at (" << eh.row << ","
                   << eh.col << "), max_rel " << eh.max_rel);
    CHECK(eh.max_rel < kTolerance);
    CHECK((hess - hess.transpose()).cwiseAbs().maxCoeff() == 0.0);  // mirrored, not computed twice
    CHECK(jac.cwiseAbs().maxCoeff() > 0.1);                         // the check is not vacuous
    CHECK(hess.cwiseAbs().maxCoeff() > 1e-3);
  }
}

TEST_CASE(
    "two delays on different states: discrete, euler and rk4 derivatives match central "
    "differences",
    "[expr][derivatives]") {
  SECTION("discrete (lag)") {
    const auto f =
        expr::CompileModel(TwoDelaySpec(ModelSpec::Kind::kDiscrete, ModelSpec::Method::kEuler));
    CHECK(f->active_blocks() == std::vector<int>{0, 1, 3});
    CHECK(f->num_delays() == 3);
    CheckModelDerivatives(*f, 0.0, 11, -0.8, 0.8);
  }
  SECTION("ode euler (delay in seconds)") {
    const auto f =
        expr::CompileModel(TwoDelaySpec(ModelSpec::Kind::kOde, ModelSpec::Method::kEuler));
    CHECK(f->active_blocks() == std::vector<int>{0, 1, 3});
    CheckModelDerivatives(*f, 0.0, 12, -0.8, 0.8);
  }
  SECTION("ode rk4: each delay activates lags l and l - 1") {
    const auto f = expr::CompileModel(TwoDelaySpec(ModelSpec::Kind::kOde, ModelSpec::Method::kRk4));
    CHECK(f->active_blocks() == std::vector<int>{0, 1, 2, 3});
    CheckModelDerivatives(*f, 0.0, 13, -0.8, 0.8);
  }
}

TEST_CASE("CSTR as an ode: euler and rk4 derivatives match central differences",
          "[expr][derivatives]") {
  // Temperatures and concentrations in [-0.2, 0.3] as in test_model_derivatives (the
  // Arrhenius factor stays <= ~26); u in the same box is enough for the control terms.
  for (auto method : {ModelSpec::Method::kEuler, ModelSpec::Method::kRk4}) {
    const auto f = expr::CompileModel(CstrOdeSpec(0.05, 0.15, method));
    INFO((method == ModelSpec::Method::kEuler ? "euler" : "rk4"));
    CHECK(f->active_blocks() == (method == ModelSpec::Method::kEuler ? std::vector<int>{0, 3}
                                                                     : std::vector<int>{0, 2, 3}));
    CheckModelDerivatives(*f, 0.0, 21, -0.2, 0.3);
  }
}

TEST_CASE("a time-varying ode: derivatives at t, and the plain overrides read t from the window",
          "[expr][derivatives]") {
  ModelSpec spec;
  spec.kind = ModelSpec::Kind::kOde;
  spec.method = ModelSpec::Method::kRk4;
  spec.dt = 0.1;
  spec.states = {"x", "y"};
  spec.controls = {"u"};
  spec.equations = {{"x", "y*cos(2*t) + lag(y, 2)"}, {"y", "-sin(x)*exp(-0.1*t) + u*y"}};
  const auto f = expr::CompileModel(spec);
  CHECK(f->uses_time());
  CheckModelDerivatives(*f, 0.37, 31, -1.0, 1.0);
  WindowBuffer w(2, f->num_delays());
  w.storage.setRandom();
  Vector u = Vector::Constant(1, 0.3), next(2), at(2);
  f->Next(w.view(0.37), u, next, nullptr);
  f->NextAt(w.view(), u, 0.37, at, nullptr);
  CHECK(next == at);  // the same program with the same t: bit for bit
  f->Next(w.view(0.5), u, next, nullptr);
  CHECK(next != at);  // t enters (cos(2 t), exp(-0.1 t))
}

TEST_CASE("rk4 of a linear ode with a delay is the hand-written RK4 step with interpolated delays",
          "[expr][rk4]") {
  // dx/dt = -x + 0.5 x(t - 2 dt) + u: the stage values are spelled out in the header of
  // expression_dynamics.hpp; here they are computed by hand.
  ModelSpec spec;
  spec.kind = ModelSpec::Kind::kOde;
  spec.method = ModelSpec::Method::kRk4;
  spec.dt = 0.2;
  spec.states = {"x"};
  spec.controls = {"u"};
  spec.equations = {{"x", "-x + 0.5*delay(x, 0.4) + u"}};
  const auto f = expr::CompileModel(spec);
  REQUIRE(f->active_blocks() == std::vector<int>{0, 1, 2});
  WindowBuffer w(1, 2);
  w.block(0)[0] = 0.3;   // x_i
  w.block(1)[0] = -0.4;  // x_{i-1}
  w.block(2)[0] = 0.9;   // x_{i-2}
  Vector u(1);
  u << 0.25;
  const double h = 0.2, x = 0.3, d0 = 0.9, dh = 0.5 * (0.9 - 0.4), d1 = -0.4;
  const auto F = [&](double state, double delayed) { return -state + 0.5 * delayed + u[0]; };
  const double k1 = F(x, d0), k2 = F(x + h / 2 * k1, dh), k3 = F(x + h / 2 * k2, dh),
               k4 = F(x + h * k3, d1);
  const double expected = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
  Vector next(1);
  f->Next(w.view(), u, next, f->CreateScratch().get());
  // The same operations in a different association order: a few ulps of |x| ~ 0.3.
  CHECK(next[0] == Approx(expected).epsilon(1e-14));
}

TEST_CASE("CSTR as an ode matches EulerDiscretization(TwoStageCstr) to 1e-12", "[expr][cstr]") {
  for (int k : {0, 1, 10}) {
    const double dt = 0.05;
    const auto mine = expr::CompileModel(CstrOdeSpec(dt, k * dt, ModelSpec::Method::kEuler));
    const EulerDiscretization builtin(std::make_shared<TwoStageCstr>(), dt, k);
    INFO("k = " << k);
    REQUIRE(mine->active_blocks() == builtin.active_blocks());
    REQUIRE(mine->num_delays() == k);
    std::mt19937 rng(40 + k);
    auto s1 = mine->CreateScratch();
    auto s2 = builtin.CreateScratch();
    for (int sample = 0; sample < 5; ++sample) {
      WindowBuffer w(4, k);
      w.storage = RandomMatrix(rng, 4, k + 1, -0.2, 0.3);
      const Vector u = RandomVector(rng, 2, -1.0, 2.0), lambda = RandomVector(rng, 4);
      const int size = builtin.stacked_dim();
      Vector n1(4), n2(4);
      Matrix j1(4, size), j2(4, size), h1(size, size), h2(size, size);
      mine->Next(w.view(), u, n1, s1.get());
      builtin.Next(w.view(), u, n2, s2.get());
      mine->Jacobian(w.view(), u, j1, s1.get());
      builtin.Jacobian(w.view(), u, j2, s2.get());
      mine->HessianContraction(w.view(), u, lambda, h1, s1.get());
      builtin.HessianContraction(w.view(), u, lambda, h2, s2.get());
      // Same formulas, differently associated (symbolic vs hand-written derivatives): rounding
      // differences of a few ulps of the largest entry.
      CHECK(RelativeDifference(n1, n2) < 1e-12);
      CHECK(RelativeDifference(j1, j2) < 1e-12);
      CHECK(RelativeDifference(h1, h2) < 1e-12);
    }
  }
}

TEST_CASE("the issue's linear example matches LinearDelayedDynamics to 1e-13", "[expr][linear]") {
  const auto mine = expr::CompileModel(LinearDiscreteSpec());
  std::vector<Matrix> lags(4, Matrix::Zero(2, 2));
  lags[0] << 1, 0.1, 0, 1;
  lags[3] << 0, 0, -0.05, 0;
  Matrix B(2, 1);
  B << 0, 0.1;
  const LinearDelayedDynamics builtin(lags, B, Vector::Zero(2));
  REQUIRE(mine->active_blocks() == builtin.active_blocks());
  REQUIRE(mine->num_delays() == 3);
  std::mt19937 rng(7);
  for (int sample = 0; sample < 5; ++sample) {
    WindowBuffer w(2, 3);
    w.storage = RandomMatrix(rng, 2, 4, -2.0, 2.0);
    const Vector u = RandomVector(rng, 1, -2.0, 2.0), lambda = RandomVector(rng, 2);
    Vector n1(2), n2(2);
    Matrix j1(2, 5), j2(2, 5), h1(5, 5), h2(5, 5);
    mine->Next(w.view(), u, n1, nullptr);
    builtin.Next(w.view(), u, n2, nullptr);
    mine->Jacobian(w.view(), u, j1, nullptr);
    builtin.Jacobian(w.view(), u, j2, nullptr);
    mine->HessianContraction(w.view(), u, lambda, h1, nullptr);
    builtin.HessianContraction(w.view(), u, lambda, h2, nullptr);
    // A sum of three products either way, in another order: a few ulps of |x| ~ 2.
    CHECK(RelativeDifference(n1, n2) < 1e-13);
    CHECK(RelativeDifference(j1, j2) < 1e-13);
    CHECK(h1.cwiseAbs().maxCoeff() == 0.0);  // a linear map has no curvature, exactly
  }
}

// ---------------------------------------------------------------------------------------------
// Costs

// Gradient (x^0 then u) and full Hessian of a cost at a window and control.
void CostDerivativesAt(const expr::ExpressionCost& cost, const WindowBuffer& w, const Vector& u,
                       int n, int m, int k, Vector& gradient, Matrix& hessian) {
  CostDerivatives d;
  d.Resize(n, m, k + 1);
  cost.Derivatives(w.view(), u, d, nullptr);
  gradient.resize(n + m);
  gradient << d.state_gradient.col(0), d.control_gradient;
  hessian.resize(n + m, n + m);
  hessian << d.state_hessian.leftCols(n), d.cross_hessian, d.cross_hessian.transpose(),
      d.control_hessian;
  // Blocks j >= 1 are untouched by a current-state cost: exactly zero.
  CHECK(d.state_gradient.rightCols(k).cwiseAbs().sum() == 0.0);
  CHECK(d.state_hessian.rightCols(n * k).cwiseAbs().sum() == 0.0);
}

TEST_CASE("expression costs: gradient and Hessian match central differences", "[expr][cost]") {
  expr::CostSpec spec;
  spec.states = {"a", "b", "c"};
  spec.controls = {"u", "w"};
  spec.parameters = {{"q", 2.0}};
  spec.num_delays = 2;
  const int n = 3, k = 2;
  for (bool terminal : {false, true}) {
    spec.terminal = terminal;
    spec.expression =
        terminal ? "cosh(a - b) + c^2*b + sqrt(1 + a^2 + c^2) + q*a"
                 : "q*(a - 0.5)^2 + sin(a*b) + exp(0.3*c)*u^2 + 0.1*w^4 + u*w*b + log(2 + a^2)";
    const auto cost = expr::CompileCost(spec);
    const int m = terminal ? 0 : 2;
    INFO((terminal ? "terminal" : "stage"));
    CHECK(cost->HasStateHessianBlock(0));
    CHECK(!cost->HasStateHessianBlock(1));
    std::mt19937 rng(terminal ? 5 : 6);
    for (int sample = 0; sample < 3; ++sample) {
      WindowBuffer w(n, k);
      w.storage = RandomMatrix(rng, n, k + 1);
      const Vector u0 = RandomVector(rng, m);
      Vector z0(n + m);
      z0 << w.block(0), u0;
      const auto at = [&](const Vector& z, WindowBuffer& ww, Vector& uu) {
        ww = w;
        ww.block(0) = z.head(n);
        uu = z.tail(m);
      };
      const std::function<double(const Vector&)> value = [&](const Vector& z) {
        WindowBuffer ww = w;
        Vector uu;
        at(z, ww, uu);
        return cost->Value(ww.view(), uu, nullptr);
      };
      const VectorFunction grad = [&](const Vector& z) {
        WindowBuffer ww = w;
        Vector uu, g;
        Matrix h;
        at(z, ww, uu);
        CostDerivativesAt(*cost, ww, uu, n, m, k, g, h);
        return g;
      };
      Vector g;
      Matrix h;
      CostDerivativesAt(*cost, w, u0, n, m, k, g, h);
      // Same budget as the models (kStep, kTolerance above): unit-scale smooth functions.
      const DerivativeError eg = CheckGradient(value, z0, g, kStep);
      INFO("gradient max_abs " << eg.max_abs << " at " << eg.col);
      CHECK(eg.max_rel < kTolerance);
      const DerivativeError eh = CheckJacobian(grad, z0, h, kStep);
      INFO("Hessian max_abs " << eh.max_abs << " at (" << eh.row << "," << eh.col << ")");
      CHECK(eh.max_rel < kTolerance);
      CHECK(h.cwiseAbs().maxCoeff() > 0.1);
    }
  }
}

TEST_CASE("a quadratic expression cost equals QuadraticWindowCost (current window)",
          "[expr][cost]") {
  expr::CostSpec spec;
  spec.states = {"x1", "x2", "x3", "x4"};
  spec.controls = {"u1", "u2"};
  spec.num_delays = 10;
  spec.expression = "0.5*((x1 - 0.1)^2 + x2^2 + x3^2 + x4^2) + 0.05*(u1^2 + u2^2)";
  const auto mine = expr::CompileCost(spec);
  Vector target = Vector::Zero(4);
  target[0] = 0.1;
  const QuadraticWindowCost builtin(Matrix::Identity(4, 4), 0.1 * Matrix::Identity(2, 2), target,
                                    CostWindow::kCurrent, 10);
  std::mt19937 rng(9);
  WindowBuffer w(4, 10);
  w.storage = RandomMatrix(rng, 4, 11);
  const Vector u = RandomVector(rng, 2);
  CostDerivatives a, b;
  a.Resize(4, 2, 11);
  b.Resize(4, 2, 11);
  mine->Derivatives(w.view(), u, a, nullptr);
  builtin.Derivatives(w.view(), u, b, nullptr);
  // Sums of a few squares of unit-scale numbers, associated differently: a few ulps.
  CHECK(RelativeDifference(mine->Value(w.view(), u, nullptr), builtin.Value(w.view(), u, nullptr)) <
        1e-14);
  CHECK(RelativeDifference(a.state_gradient, b.state_gradient) < 1e-14);
  CHECK(RelativeDifference(a.control_gradient, b.control_gradient) < 1e-14);
  CHECK(RelativeDifference(a.state_hessian, b.state_hessian) < 1e-14);
  CHECK(RelativeDifference(a.control_hessian, b.control_hessian) < 1e-14);
  CHECK(a.cross_hessian.cwiseAbs().maxCoeff() == 0.0);
}

}  // namespace
}  // namespace test
}  // namespace ddpd
