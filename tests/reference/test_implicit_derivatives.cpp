// SPDX-License-Identifier: BSD-3-Clause
// The implicit integrators (implicit_euler, trapezoidal) of ode expression models: the step
// against its closed form on linear models with a state delay (which window slot a delay reads
// at t_i + dt), and f_z and lambda . f_zz (implicit function theorem) against central
// differences of Next and of z -> f_z(z)^T lambda, on models with two state delays.

#include <catch2/catch.hpp>

#include "ddpd/expr/implicit_dynamics.hpp"
#include "expression_models.hpp"
#include "test_helpers.hpp"

namespace ddpd {
namespace test {
namespace {

using expr::ModelSpec;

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

// Central differences with h = 1e-6 as in test_expression_derivatives: |f| ~ 1..10 and
// |f'''| ~ 10..100 on these boxes give ~1e-10 absolute truncation plus rounding. Newton adds
// nothing visible: it stops at |dy| <= 1e-10 (1 + |y|) and converges quadratically, so the
// returned y is within ~1e-20 of the exact root wherever it stops. 1e-7 normwise relative is
// 1000x the expected error and far below a missing term of the implicit-function formulas (O(1)).
constexpr double kStep = 1e-6;
constexpr double kTolerance = 1e-7;

void CheckDerivatives(const expr::ExpressionDynamics& f, double t, std::uint32_t seed, double lo,
                      double hi) {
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
    Vector y(n);
    f.NextAt(p.window.view(), p.u, t, y, scratch.get());
    const int iterations = expr::ImplicitDynamics::LastIterations(*scratch);
    INFO("sample " << sample << ": Newton iterations " << iterations << ", y " << y.transpose()
                   << ", window " << p.window.storage);
    REQUIRE(y.allFinite());
    CHECK(iterations >= 2);  // a real solve (the predictor is not the root)
    Matrix jac(n, size), hess(size, size);
    f.JacobianAt(p.window.view(), p.u, t, jac, scratch.get());
    f.HessianContractionAt(p.window.view(), p.u, t, lambda, hess, scratch.get());
    const DerivativeError ej = CheckJacobian(next, z0, jac, kStep);
    INFO("Jacobian max_abs " << ej.max_abs << " at (" << ej.row << "," << ej.col << "), max_rel "
                             << ej.max_rel);
    CHECK(ej.max_rel < kTolerance);
    const DerivativeError eh = CheckJacobian(jacobian_t_lambda, z0, hess, kStep);
    INFO("Hessian max_abs " << eh.max_abs << " at (" << eh.row << "," << eh.col << "), max_rel "
                            << eh.max_rel);
    CHECK(eh.max_rel < kTolerance);
    CHECK((hess - hess.transpose()).cwiseAbs().maxCoeff() == 0.0);
    CHECK(jac.cwiseAbs().maxCoeff() > 0.1);  // the checks are not vacuous
    CHECK(hess.cwiseAbs().maxCoeff() > 1e-3);
  }
}

ModelSpec WithMethod(ModelSpec spec, ModelSpec::Method method) {
  spec.method = method;
  return spec;
}

TEST_CASE("implicit steps of a linear delayed ode equal their closed forms", "[expr][implicit]") {
  // dx/dt = -a x + b x(t - 2 dt) + u: at t_i + dt the delay reads x_{i-1}, at t_i x_{i-2}.
  ModelSpec spec;
  spec.kind = ModelSpec::Kind::kOde;
  spec.dt = 0.1;
  spec.states = {"x"};
  spec.controls = {"u"};
  spec.parameters = {{"a", 30.0}, {"b", 2.0}};
  spec.equations = {{"x", "-a*x + b*delay(x, 0.2) + u"}};
  const double dt = 0.1, a = 30, b = 2, u = 0.7;
  const double x0 = 0.4, x1 = -0.3, x2 = 0.9;  // x_i, x_{i-1}, x_{i-2}
  Vector y(1);
  const Vector control = Vector::Constant(1, u);
  const auto step = [&](const expr::ExpressionDynamics& f) {
    WindowBuffer window(1, f.num_delays());
    const double values[] = {x0, x1, x2};
    for (int j = 0; j <= f.num_delays(); ++j) window.block(j)[0] = values[j];
    f.Next(window.view(), control, y, nullptr);
    return y[0];
  };
  {
    const auto f = expr::CompileModel(WithMethod(spec, ModelSpec::Method::kImplicitEuler));
    CHECK(f->active_blocks() == std::vector<int>{0, 1});
    CHECK(f->explicit_euler_step() == 0.0);  // not subject to Euler's stability region
    const double expected = (x0 + dt * (b * x1 + u)) / (1 + dt * a);
    CHECK(std::abs(step(*f) - expected) < 1e-15);
  }
  {
    const auto f = expr::CompileModel(WithMethod(spec, ModelSpec::Method::kTrapezoidal));
    CHECK(f->active_blocks() == std::vector<int>{0, 1, 2});
    CHECK(f->num_delays() == 2);
    const double expected =
        (x0 * (1 - dt * a / 2) + dt / 2 * (b * (x2 + x1) + 2 * u)) / (1 + dt * a / 2);
    CHECK(std::abs(step(*f) - expected) < 1e-15);
  }
}

TEST_CASE("implicit_euler and trapezoidal derivatives match central differences",
          "[expr][implicit][derivatives]") {
  for (auto method : {ModelSpec::Method::kImplicitEuler, ModelSpec::Method::kTrapezoidal}) {
    const bool trapezoidal = method == ModelSpec::Method::kTrapezoidal;
    INFO((trapezoidal ? "trapezoidal" : "implicit_euler"));
    SECTION(std::string("two delays, every function: ") +
            (trapezoidal ? "trapezoidal" : "implicit_euler")) {
      // delay(a, 0.3) and delay(b, 0.1) at dt = 0.1: lags 3 and 1 at t_i, 2 and 0 at t_i + dt.
      const auto f = expr::CompileModel(
          WithMethod(TwoDelaySpec(ModelSpec::Kind::kOde, ModelSpec::Method::kEuler), method));
      CHECK(f->active_blocks() ==
            (trapezoidal ? std::vector<int>{0, 1, 2, 3} : std::vector<int>{0, 2}));
      CheckDerivatives(*f, 0.0, 31, -0.8, 0.8);
    }
    SECTION(std::string("the CSTR, delay 0.15 s: ") +
            (trapezoidal ? "trapezoidal" : "implicit_euler")) {
      // A smaller box than the explicit tests' [-0.2, 0.3]: from temperatures of about 0.1 on
      // the implicit Euler equation of this exothermic reactor keeps only its root past the
      // thermal runaway (x2 ~ 0.7), which Newton from the Euler predictor does not reach.
      const auto f = expr::CompileModel(CstrOdeSpec(0.05, 0.15, method));
      CheckDerivatives(*f, 0.0, 32, -0.05, 0.05);
    }
    SECTION(std::string("time-varying: ") + (trapezoidal ? "trapezoidal" : "implicit_euler")) {
      ModelSpec spec;
      spec.kind = ModelSpec::Kind::kOde;
      spec.method = method;
      spec.dt = 0.1;
      spec.states = {"x", "v"};
      spec.controls = {"u"};
      spec.equations = {{"x", "v + 0.3*sin(2*t)*x^2"},
                        {"v", "-4*x - 0.5*v^3 + u*cos(t) + 0.2*delay(x, 0.1)"}};
      const auto f = expr::CompileModel(spec);
      CHECK(f->uses_time());
      CheckDerivatives(*f, 1.3, 33, -0.8, 0.8);
    }
  }
}

}  // namespace
}  // namespace test
}  // namespace ddpd
