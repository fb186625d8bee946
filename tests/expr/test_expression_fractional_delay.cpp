// SPDX-License-Identifier: BSD-3-Clause
// Delays between window slots: constant fractional delays (linear and cubic interpolation of
// the slots), delays that vary with the state, the control or t (kernel weights of a clamped
// delay), their exact derivatives against central differences, and that whole delays keep
// their exact slot.

#include <catch2/catch.hpp>
#include <cmath>
#include <string>
#include <vector>

#include "ddpd/expr/expression_dynamics.hpp"
#include "derivative_checks.hpp"
#include "test_helpers.hpp"

namespace ddpd {
namespace test {
namespace {

using expr::ModelSpec;
using Interpolation = ModelSpec::Interpolation;

constexpr double kDt = 0.1;

// dx1/dt = text, dx2/dt = -x2 + u (ode, dt = 0.1); control u, v.
ModelSpec Ode(const std::string& text, ModelSpec::Method method = ModelSpec::Method::kEuler,
              Interpolation interpolation = Interpolation::kLinear, double max_delay = 0) {
  ModelSpec spec;
  spec.kind = ModelSpec::Kind::kOde;
  spec.method = method;
  spec.dt = kDt;
  spec.states = {"x1", "x2"};
  spec.controls = {"u", "v"};
  spec.parameters = {{"q", 0.25}};
  spec.equations = {{"x1", text}, {"x2", "-x2 + u"}};
  spec.delay_interpolation = interpolation;
  spec.max_delay = max_delay;
  return spec;
}

// A window of k + 1 slots whose x2 is the quadratic 0.3 + 0.2 l - 0.05 l^2 of the lag l, x1 a
// non-polynomial sequence, the carried controls (if any) their own sequences.
WindowBuffer Window(const DelayedDynamics& f) {
  const int n = f.state_dim(), k = f.num_delays();
  WindowBuffer w(n, k);
  for (int j = 0; j <= k; ++j) {
    w.block(j)[0] = 0.5 + 0.3 * std::sin(1.3 * j);
    w.block(j)[1] = 0.3 + 0.2 * j - 0.05 * j * j;
    for (int s = 2; s < n; ++s) w.block(j)[s] = 0.4 * std::cos(0.7 * j + s);
  }
  return w;
}

double Next0(const ModelSpec& spec, double t = 0) {
  const auto f = expr::CompileModel(spec);
  const WindowBuffer w = Window(*f);
  Vector u(2), next(f->state_dim());
  u << 0.6, -0.4;
  f->NextAt(w.view(t), u, t, next, nullptr);
  return next[0];
}

// x2 at lag s of the window above (its exact quadratic).
double X2(double s) { return 0.3 + 0.2 * s - 0.05 * s * s; }

TEST_CASE("fractional delays: whole delays are their slot, fractions interpolate", "[expr][frac]") {
  // 0.3 / 0.1 = 2.9999999999999996 is the whole lag 3: the same program as lag(x2, 3).
  const auto whole = expr::CompileModel(Ode("delay(x2, 0.3)"));
  const auto lag = expr::CompileModel(Ode("lag(x2, 3)"));
  CHECK(whole->next_instructions() == lag->next_instructions());
  CHECK(whole->jacobian_instructions() == lag->jacobian_instructions());
  CHECK(whole->active_blocks() == std::vector<int>{0, 3});
  CHECK(Next0(Ode("delay(x2, 0.3)")) == Next0(Ode("lag(x2, 3)")));
  // The cubic setting changes nothing for a whole delay.
  CHECK(Next0(Ode("delay(x2, 0.3)", ModelSpec::Method::kEuler, Interpolation::kCubic)) ==
        Next0(Ode("lag(x2, 3)")));

  // 0.25 s = 2.5 steps: (1 - 1/2) X_2 + 1/2 X_3 (Euler: x1 + dt * that).
  const auto frac = expr::CompileModel(Ode("delay(x2, 0.25)"));
  CHECK(frac->active_blocks() == std::vector<int>{0, 2, 3});
  const double x1 = 0.5;
  CHECK(Next0(Ode("delay(x2, 0.25)")) == Approx(x1 + kDt * 0.5 * (X2(2) + X2(3))).epsilon(1e-15));
  // Cubic (Catmull-Rom) reproduces a quadratic of the lag exactly away from lag 0...
  for (double tau : {0.13, 0.25, 0.37})
    CHECK(Next0(Ode("delay(x2, " + std::to_string(tau) + ")", ModelSpec::Method::kEuler,
                    Interpolation::kCubic)) == Approx(x1 + kDt * X2(tau / kDt)).epsilon(1e-14));
  // ...and at 0 < s < 1 the one-sided slope X_0 - X_1 at lag 0 reproduces straight lines: x2
  // of a linear window (x2 + x1 - x1 keeps the test's quadratic out of it: use lag 0 and 1 of
  // x2 = 0.3 + 0.2 l - 0.05 l^2, slots 0, 1, 2 = 0.3, 0.45, 0.5 and compare with the formula).
  {
    const double theta = 0.4;  // 0.04 s
    const double h00 = (2 * theta - 3) * theta * theta + 1, h10 = ((theta - 2) * theta + 1) * theta;
    const double h01 = (3 - 2 * theta) * theta * theta, h11 = (theta - 1) * theta * theta;
    const double expected =
        h00 * X2(0) + h10 * (X2(1) - X2(0)) + h01 * X2(1) + h11 * (X2(2) - X2(0)) / 2;
    CHECK(Next0(Ode("delay(x2, 0.04)", ModelSpec::Method::kEuler, Interpolation::kCubic)) ==
          Approx(x1 + kDt * expected).epsilon(1e-14));
  }
}

TEST_CASE("fractional delays: f and J are continuous in the delay", "[expr][frac]") {
  for (Interpolation interpolation : {Interpolation::kLinear, Interpolation::kCubic})
    for (double whole : {0.0, 0.1, 0.3}) {
      INFO("tau = " << whole << (interpolation == Interpolation::kCubic ? " cubic" : " linear"));
      const double at = Next0(Ode("delay(x2, " + std::to_string(whole) + ")",
                                  ModelSpec::Method::kEuler, interpolation));
      // 1e-6 steps either side (beyond the 1e-9 of a whole delay): f moves by at most about
      // 1e-6 * dt * |slope of x2 per step| ~ 3e-8.
      for (double e : {-1e-7, 1e-7}) {
        if (whole + e < 0) continue;
        char text[64];
        std::snprintf(text, sizeof text, "delay(x2, %.17g)", whole + e);
        const double near = Next0(Ode(text, ModelSpec::Method::kEuler, interpolation));
        CHECK(std::abs(near - at) < 1e-7);
        CHECK(near != at);  // not the whole slot: the interpolated path
      }
    }
  // J: the weight of slot 3 goes continuously from 1 (0.3 s) to 0 (0.4 s), linear in between.
  for (double tau : {0.3, 0.325, 0.35, 0.399999}) {
    const auto f = expr::CompileModel(Ode("delay(x2, " + std::to_string(tau) + ")"));
    const WindowBuffer w = Window(*f);
    Vector u = Vector::Zero(2);
    Matrix J(f->state_dim(), f->stacked_dim());
    f->Jacobian(w.view(), u, J, nullptr);
    const auto& blocks = f->active_blocks();
    const int a3 = static_cast<int>(std::find(blocks.begin(), blocks.end(), 3) - blocks.begin());
    CHECK(J(0, a3 * 2 + 1) == Approx(kDt * (1 - (tau / kDt - 3))).epsilon(1e-9));
  }
}

TEST_CASE("fractional delays of a control: the interpolation of past controls", "[expr][frac]") {
  // 0.15 s = 1.5 steps of u: (u_{i-1} + u_{i-2}) / 2, u_{i-1} = p at lag 0, u_{i-2} at lag 1.
  const auto f = expr::CompileModel(Ode("delay(u, 0.15)"));
  REQUIRE(f->control_history() != nullptr);
  CHECK(f->control_history()->longest_lag == std::vector<int>{2});
  const WindowBuffer w = Window(*f);
  Vector u(2), next(3);
  u << 0.6, -0.4;
  f->Next(w.view(), u, next, nullptr);
  CHECK(next[0] == Approx(0.5 + kDt * 0.5 * (w.block(0)[2] + w.block(1)[2])).epsilon(1e-15));
  // Below one step: (1 - theta) u_i + theta u_{i-1}.
  const auto g = expr::CompileModel(Ode("delay(u, 0.03)"));
  const WindowBuffer wg = Window(*g);
  g->Next(wg.view(), u, next, nullptr);
  CHECK(next[0] == Approx(0.5 + kDt * (0.7 * 0.6 + 0.3 * wg.block(0)[2])).epsilon(1e-14));
}

TEST_CASE("varying delays: a constant value reads the constant delay's weights", "[expr][vary]") {
  // 0.25*x1/x1 is 0.25 but not folded: the kernel path, which must give the fractional weights.
  for (Interpolation interpolation : {Interpolation::kLinear, Interpolation::kCubic})
    for (const char* tau : {"0.25", "0.04", "0.3"}) {
      INFO(tau);
      const std::string c = std::string("delay(x2, ") + tau + ")";
      const std::string v = std::string("delay(x2, ") + tau + "*x1/x1)";
      const double constant = Next0(Ode(c, ModelSpec::Method::kEuler, interpolation));
      const double varying = Next0(Ode(v, ModelSpec::Method::kEuler, interpolation, 0.5));
      CHECK(varying == Approx(constant).epsilon(1e-14));
    }
}

TEST_CASE("varying delays: the window, clamping and its count", "[expr][vary]") {
  // max_delay 0.5 s: slots 0..5 (linear), 0..6 (cubic), all active.
  auto f = expr::CompileModel(
      Ode("delay(x2, q*x1^2 + t)", ModelSpec::Method::kEuler, Interpolation::kLinear, 0.5));
  CHECK(f->num_delays() == 5);
  CHECK(f->active_blocks() == std::vector<int>{0, 1, 2, 3, 4, 5});
  CHECK(f->num_varying_delays() == 1);
  f = expr::CompileModel(
      Ode("delay(x2, q*x1^2 + t)", ModelSpec::Method::kEuler, Interpolation::kCubic, 0.5));
  CHECK(f->num_delays() == 6);
  // A delay beyond max_delay is the oldest slot; one below 0 the newest; both are counted.
  f = expr::CompileModel(
      Ode("delay(x2, t)", ModelSpec::Method::kEuler, Interpolation::kLinear, 0.5));
  const WindowBuffer w = Window(*f);
  Vector u = Vector::Zero(2), next(2);
  int counts[1] = {0};
  f->NextAt(w.view(), u, 2.0, next, nullptr);
  CHECK(next[0] == Approx(0.5 + kDt * X2(5)).epsilon(1e-15));
  f->CountClampedDelays(w.view(), u, 2.0, counts, nullptr);
  f->NextAt(w.view(), u, -1.0, next, nullptr);
  CHECK(next[0] == Approx(0.5 + kDt * X2(0)).epsilon(1e-15));
  f->CountClampedDelays(w.view(), u, -1.0, counts, nullptr);
  f->CountClampedDelays(w.view(), u, 0.5, counts, nullptr);  // exactly max_delay: inside
  f->CountClampedDelays(w.view(), u, 0.2, counts, nullptr);
  CHECK(counts[0] == 2);
  // Along a trajectory (states n x (N + 1 + k), controls m x N, t_i = i dt): 0.0 .. 0.9 s.
  Matrix states = Matrix::Constant(2, 10 + 1 + 5, 0.1), controls = Matrix::Zero(2, 10);
  const auto warnings = f->ClampedDelayWarnings(states, controls, kDt);
  REQUIRE(warnings.size() == 1);
  CHECK(warnings[0] ==
        "the delay delay(x2, t) in the equation of x1 left [0, max_delay] (5 steps) at 4 of 10 "
        "steps of the returned trajectory and was clamped there (raise model.max_delay or bound "
        "what the delay depends on)");
}

TEST_CASE("varying delays: the errors", "[expr][vary][errors]") {
  const auto issue = [](const ModelSpec& spec) {
    try {
      expr::CompileModel(spec);
    } catch (const expr::ExpressionError& e) {
      REQUIRE(e.issues().size() == 1);
      return e.issues()[0];
    }
    FAIL("no error");
    return expr::ExpressionIssue{};
  };
  auto i = issue(Ode("x1 + delay(x2, x1)"));
  CHECK(i.column == 16);
  CHECK(i.expected == "model.max_delay (seconds) for a delay that varies");
  i = issue(Ode("delay(x2, x1)", ModelSpec::Method::kEuler, Interpolation::kLinear, -1));
  CHECK(i.part == expr::Part::kModel);
  CHECK(i.name == "max_delay");
  CHECK(i.expected == "a finite max_delay >= 0 (seconds)");
  CHECK(i.found == "-1");
  i = issue(Ode("delay(x2, x1)", ModelSpec::Method::kEuler, Interpolation::kLinear, INFINITY));
  CHECK(i.found == "inf");
  i = issue(Ode("delay(x2, x1)", ModelSpec::Method::kEuler, Interpolation::kLinear, 1e6));
  CHECK(i.expected == "a max_delay of at most 1000000 steps");
}

// Points where no delay sits within the difference step of a slot (a kink of the kernels).
void CheckModel(const std::string& text, ModelSpec::Method method, Interpolation interpolation) {
  ModelSpec spec = Ode(text, method, interpolation, 0.6);
  spec.equations[1].text = "-x2 + u*delay(x1, 0.18 + 0.1*v^2) + x1*v";
  const auto f = expr::CompileModel(spec);
  const WindowBuffer w = Window(*f);
  Vector u(2), lambda(f->state_dim());
  u << 0.8, 0.55;
  for (int r = 0; r < lambda.size(); ++r) lambda[r] = 0.7 - 0.3 * r;
  CheckAgainstDifferences(*f, w, u, lambda, 0.13);
}

TEST_CASE("varying delays: exact first and second derivatives", "[expr][vary]") {
  // A state-dependent delay (x1 in the tau), a control-dependent one (L / w with w = u), a
  // varying delay of a control, and t.
  const std::string text =
      "-x1 + x2*delay(x2, 0.12 + 0.2*x1^2) + delay(x1, 0.09/u) + 0.5*delay(v, 0.05 + 0.1*x2^2 + "
      "0.1*t)";
  for (auto method : {ModelSpec::Method::kEuler, ModelSpec::Method::kRk4})
    for (auto interpolation : {Interpolation::kLinear, Interpolation::kCubic}) {
      INFO((method == ModelSpec::Method::kRk4 ? "rk4 " : "euler ")
           << (interpolation == Interpolation::kCubic ? "cubic" : "linear"));
      CheckModel(text, method, interpolation);
    }
}

TEST_CASE("fractional delays: exact derivatives of the interpolated map", "[expr][frac]") {
  for (auto method : {ModelSpec::Method::kEuler, ModelSpec::Method::kRk4})
    for (auto interpolation : {Interpolation::kLinear, Interpolation::kCubic})
      CheckModel(
          "-x1 + x2*delay(x2, 0.125)^2 + sin(delay(x1, 0.035)) + delay(u, 0.15)*delay(v, 0.27)",
          method, interpolation);
}

TEST_CASE("varying lags in a discrete model: max_delay in steps", "[expr][vary]") {
  ModelSpec spec;
  spec.kind = ModelSpec::Kind::kDiscrete;
  spec.states = {"x"};
  spec.controls = {"u"};
  spec.equations = {{"x", "0.5*x + lag(x, 1.5 + u)"}};
  spec.max_delay = 3;
  const auto f = expr::CompileModel(spec);
  CHECK(f->num_delays() == 3);
  WindowBuffer w(1, 3);
  for (int j = 0; j <= 3; ++j) w.block(j)[0] = 1.0 + j;  // x at lag l is 1 + l
  Vector u(1), next(1);
  u << 0.25;  // 1.75 steps: 0.25 X_1 + 0.75 X_2 = 2.75
  f->Next(w.view(), u, next, nullptr);
  CHECK(next[0] == Approx(0.5 + 2.75).epsilon(1e-15));
}

}  // namespace
}  // namespace test
}  // namespace ddpd
