// SPDX-License-Identifier: BSD-3-Clause
// Input delays (dead time): lag()/delay() of a control compiles to a model that carries the past
// controls as states. It must be the same map, entry by entry, as the model written by hand
// with shift states s1_{i+1} = u, s2_{i+1} = s1, ..., and its new derivative entries must agree
// with central differences.

#include <catch2/catch.hpp>
#include <regex>
#include <string>
#include <vector>

#include "ddpd/expr/expression_dynamics.hpp"
#include "derivative_checks.hpp"
#include "test_helpers.hpp"

namespace ddpd {
namespace test {
namespace {

using expr::ExpressionError;
using expr::ExpressionIssue;
using expr::ModelSpec;

constexpr double kDt = 0.1;

// dx/dt with placeholders: X1, X2 the current states, Y = x2 two steps back, P1..P3 = u one to
// three steps back, Q1 = v one step back, U, V the current controls.
const char* const kF1 = "-X1 + 0.2*sin(P2) + 0.1*Y*U + 0.05*Q1^2 + 0.3*P3*X2";
const char* const kF2 = "-0.5*X2 + tanh(P1)*Q1 + exp(-X1)*V + Y*P2*X1";

std::string Replace(std::string text, const std::vector<std::pair<std::string, std::string>>& r) {
  // One pass per placeholder; no replacement text contains a placeholder (they are upper case).
  for (const auto& [from, to] : r)
    text = std::regex_replace(text, std::regex("\\b" + from + "\\b"), to);
  return text;
}

// The native delays: lag() and delay() of the controls, mixed with a state delay.
const std::vector<std::pair<std::string, std::string>> kNative = {
    {"Y", "lag(x2, 2)"}, {"P1", "delay(u, 0.1)"},
    {"P2", "lag(u, 2)"}, {"P3", "delay(u, 0.3)"},
    {"Q1", "lag(v, 1)"}, {"U", "u"},
    {"V", "v"},          {"X1", "x1"},
    {"X2", "x2"}};
// The hand-made form: shift states su1..su3 (u one to three steps back) and sv1.
const std::vector<std::pair<std::string, std::string>> kShift = {
    {"P1", "su1"}, {"P2", "su2"}, {"P3", "su3"}, {"Q1", "sv1"}, {"U", "u"}, {"V", "v"}};

ModelSpec Base(ModelSpec::Kind kind) {
  ModelSpec spec;
  spec.kind = kind;
  spec.dt = kind == ModelSpec::Kind::kOde ? kDt : 0;
  spec.states = {"x1", "x2"};
  spec.controls = {"u", "v"};
  spec.parameters = {{"h", kDt}, {"h2", kDt / 2}, {"h6", kDt / 6}};
  return spec;
}

ModelSpec NativeDiscrete() {
  ModelSpec spec = Base(ModelSpec::Kind::kDiscrete);
  auto lags = kNative;  // a discrete model has no dt: lag() only
  lags[1].second = "lag(u, 1)";
  lags[3].second = "lag(u, 3)";
  spec.equations = {{"x1", Replace(std::string("x1 + h*(") + kF1 + ")", lags)},
                    {"x2", Replace(std::string("x2 + h*(") + kF2 + ")", lags)}};
  return spec;
}

ModelSpec NativeOde(ModelSpec::Method method) {
  ModelSpec spec = Base(ModelSpec::Kind::kOde);
  spec.method = method;
  spec.equations = {{"x1", Replace(kF1, kNative)}, {"x2", Replace(kF2, kNative)}};
  return spec;
}

ModelSpec Hand(const std::vector<std::string>& next) {
  ModelSpec spec = Base(ModelSpec::Kind::kDiscrete);
  spec.states = {"x1", "x2", "su1", "su2", "su3", "sv1"};
  spec.equations = {{"x1", next[0]}, {"x2", next[1]}, {"su1", "u"},
                    {"su2", "su1"},  {"su3", "su2"},  {"sv1", "v"}};
  return spec;
}

// Euler (and the discrete model, which is written as the same Euler step).
ModelSpec HandEuler() {
  const auto r = [](const char* F, const char* x) {
    auto map = kShift;
    map.insert(map.end(), {{"Y", "lag(x2, 2)"}, {"X1", "x1"}, {"X2", "x2"}});
    return std::string(x) + " + h*(" + Replace(F, map) + ")";
  };
  return Hand({r(kF1, "x1"), r(kF2, "x2")});
}

// RK4 written out: the stages nest the previous one's text; the delayed state at the stage
// times is the interpolation of the header (D(1/2) the mean, D(1) the newer slot), the past
// controls are held over the step (the shift states do not change within it).
ModelSpec HandRk4() {
  const auto stage = [](const std::vector<std::string>& k, const std::string& step,
                        const std::string& y) {
    std::vector<std::string> out;
    for (const char* F : {kF1, kF2}) {
      auto map = kShift;
      map.push_back({"Y", y});
      map.push_back({"X1", k.empty() ? "x1" : "(x1 + " + step + "*(" + k[0] + "))"});
      map.push_back({"X2", k.empty() ? "x2" : "(x2 + " + step + "*(" + k[1] + "))"});
      out.push_back(Replace(F, map));
    }
    return out;
  };
  const auto k1 = stage({}, "", "lag(x2, 2)");
  const auto k2 = stage(k1, "h2", "(0.5*(lag(x2, 2) + lag(x2, 1)))");
  const auto k3 = stage(k2, "h2", "(0.5*(lag(x2, 2) + lag(x2, 1)))");
  const auto k4 = stage(k3, "h", "lag(x2, 1)");
  std::vector<std::string> next;
  for (int s = 0; s < 2; ++s)
    next.push_back(std::string(s == 0 ? "x1" : "x2") + " + h6*((" + k1[s] + ") + 2*(" + k2[s] +
                   ") + 2*(" + k3[s] + ") + (" + k4[s] + "))");
  return Hand(next);
}

// A consistent past: states at lags 0..2, u and v at steps i-1 .. i-6, current controls.
struct Past {
  double x[3][2] = {{0.3, -0.7}, {0.45, 0.2}, {-0.25, 0.6}};  // x[lag][state]
  double u[7] = {0.4, -0.35, 0.8, 0.15, -0.6, 0.5, 0.9};      // u[q] = u_{i-q}
  double v[7] = {-0.2, 0.55, -0.45, 0.3, 0.7, -0.1, 0.25};
};

// The native window: x1, x2, p_u = u_{i-1-j}, p_v = v_{i-1-j} at lag j.
WindowBuffer NativeWindow(const Past& p, int k) {
  WindowBuffer w(4, k);
  for (int j = 0; j <= k; ++j)
    w.block(j) << p.x[std::min(j, 2)][0], p.x[std::min(j, 2)][1], p.u[1 + j], p.v[1 + j];
  return w;
}
// The hand window: x1, x2, su_r = u_{i-j-r}, sv1 = v_{i-j-1} at lag j.
WindowBuffer HandWindow(const Past& p, int k) {
  WindowBuffer w(6, k);
  for (int j = 0; j <= k; ++j)
    w.block(j) << p.x[std::min(j, 2)][0], p.x[std::min(j, 2)][1], p.u[j + 1], p.u[j + 2],
        p.u[j + 3], p.v[j + 1];
  return w;
}

// The hand model's z column of the native z column (-1: the hand map cannot depend on it).
std::vector<int> ColumnMap(const DelayedDynamics& native, const DelayedDynamics& hand) {
  const int n = native.state_dim(), nh = hand.state_dim(), m = native.control_dim();
  const auto& blocks = native.active_blocks();
  const auto& hand_blocks = hand.active_blocks();
  const auto hand_column = [&](int block, int state) {
    const auto it = std::find(hand_blocks.begin(), hand_blocks.end(), block);
    return it == hand_blocks.end() ? -1 : static_cast<int>(it - hand_blocks.begin()) * nh + state;
  };
  std::vector<int> map;
  for (size_t a = 0; a < blocks.size(); ++a)
    for (int s = 0; s < n; ++s) {
      const int j = blocks[a];
      if (s < 2) map.push_back(hand_column(j, s));
      // p_u at lag j is u_{i-1-j}: su_{j+1} at lag 0 when the hand model has that shift state.
      else if (s == 2)
        map.push_back(j + 1 <= 3 ? hand_column(0, 2 + j) : -1);
      else
        map.push_back(j == 0 ? hand_column(0, 5) : -1);
    }
  for (int c = 0; c < m; ++c) map.push_back(static_cast<int>(hand_blocks.size()) * nh + c);
  return map;
}

bool Close(double a, double b) { return std::abs(a - b) <= 1e-14 * std::max(1.0, std::abs(b)); }

void CompareWithHand(const ModelSpec& native_spec, const ModelSpec& hand_spec) {
  const auto native = expr::CompileModel(native_spec);
  const auto hand = expr::CompileModel(hand_spec);
  REQUIRE(native->state_dim() == 4);
  REQUIRE(native->control_history() != nullptr);
  const ControlHistory& history = *native->control_history();
  CHECK(history.model_states == 2);
  CHECK(history.controls == std::vector<int>{0, 1});
  CHECK(history.longest_lag == std::vector<int>{3, 1});
  CHECK(native->num_delays() == 2);  // lag(x2, 2), and u_{i-3} is p_u at lag 2
  CHECK(native->active_blocks() == std::vector<int>{0, 1, 2});

  const Past past;
  const WindowBuffer wn = NativeWindow(past, native->num_delays());
  const WindowBuffer wh = HandWindow(past, hand->num_delays());
  Vector u(2);
  u << past.u[0], past.v[0];
  // Rows: x1, x2 are themselves; p_u next = u_i = su1 next, p_v next = v_i = sv1 next.
  const std::vector<int> rows = {0, 1, 2, 5};

  Vector next_n(4), next_h(6);
  native->Next(wn.view(), u, next_n, nullptr);
  hand->Next(wh.view(), u, next_h, nullptr);
  for (int r = 0; r < 4; ++r) {
    INFO("row " << r);
    CHECK(Close(next_n[r], next_h[rows[r]]));
  }
  CHECK(next_n[2] == u[0]);
  CHECK(next_n[3] == u[1]);

  const std::vector<int> columns = ColumnMap(*native, *hand);
  Matrix Jn(4, native->stacked_dim()), Jh(6, hand->stacked_dim());
  native->Jacobian(wn.view(), u, Jn, nullptr);
  hand->Jacobian(wh.view(), u, Jh, nullptr);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < native->stacked_dim(); ++c) {
      INFO("jacobian row " << r << ", column " << c);
      CHECK(Close(Jn(r, c), columns[c] < 0 ? 0.0 : Jh(rows[r], columns[c])));
    }
  // Nothing of the hand map is lost: each of its entries of these rows is an image.
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < hand->stacked_dim(); ++c)
      if (std::find(columns.begin(), columns.end(), c) == columns.end()) {
        INFO("hand jacobian row " << rows[r] << ", column " << c);
        CHECK(Jh(rows[r], c) == 0.0);
      }

  Vector lambda_n(4), lambda_h = Vector::Zero(6);
  lambda_n << 0.7, -1.3, 0.4, 0.9;
  for (int r = 0; r < 4; ++r) lambda_h[rows[r]] = lambda_n[r];
  Matrix Hn(native->stacked_dim(), native->stacked_dim());
  Matrix Hh(hand->stacked_dim(), hand->stacked_dim());
  native->HessianContraction(wn.view(), u, lambda_n, Hn, nullptr);
  hand->HessianContraction(wh.view(), u, lambda_h, Hh, nullptr);
  int nonzero = 0;
  for (int a = 0; a < native->stacked_dim(); ++a)
    for (int b = 0; b < native->stacked_dim(); ++b) {
      INFO("hessian " << a << ", " << b);
      const double expected = columns[a] < 0 || columns[b] < 0 ? 0.0 : Hh(columns[a], columns[b]);
      CHECK(Close(Hn(a, b), expected));
      nonzero += Hn(a, b) != 0.0;
    }
  CHECK(nonzero > 10);  // the comparison is not vacuous

  CheckAgainstDifferences(*native, wn, u, lambda_n, 0.0);
}

TEST_CASE("a delayed control: discrete model equals the hand-made shift states", "[expr][dead]") {
  CompareWithHand(NativeDiscrete(), HandEuler());
}

TEST_CASE("a delayed control: ode euler equals the hand-made shift states", "[expr][dead]") {
  CompareWithHand(NativeOde(ModelSpec::Method::kEuler), HandEuler());
}

TEST_CASE("a delayed control: ode rk4 (held past controls) equals the hand-made RK4",
          "[expr][dead]") {
  CompareWithHand(NativeOde(ModelSpec::Method::kRk4), HandRk4());
}

TEST_CASE("carried lags: lag 0 is the control, costs' lags and the least window", "[expr][dead]") {
  ModelSpec spec = Base(ModelSpec::Kind::kDiscrete);
  spec.equations = {{"x1", "x1 + lag(u, 0)"}, {"x2", "x2 + delay(v, 0) * 0"}};
  spec.kind = ModelSpec::Kind::kOde;
  spec.dt = kDt;
  auto f = expr::CompileModel(spec);
  CHECK(f->control_history() == nullptr);
  CHECK(f->state_dim() == 2);
  CHECK(f->num_delays() == 0);
  ModelSpec plain = spec;
  plain.equations = {{"x1", "x1 + u"}, {"x2", "x2"}};
  CHECK(f->next_instructions() == expr::CompileModel(plain)->next_instructions());

  // A cost reads u_{i-5}: carried to lag 5 (p_u at window lag 4) though f reads only u_{i-1}.
  spec.equations = {{"x1", "x1 + lag(u, 1)"}, {"x2", "x2"}};
  spec.control_history_lags = {5, 0};
  f = expr::CompileModel(spec);
  REQUIRE(f->control_history() != nullptr);
  CHECK(f->control_history()->controls == std::vector<int>{0});
  CHECK(f->control_history()->longest_lag == std::vector<int>{5});
  CHECK(f->state_dim() == 3);
  CHECK(f->num_delays() == 4);
  CHECK(f->active_blocks() == std::vector<int>{0});
  // Only v for the cost: carried although f reads no past control at all.
  spec.equations = {{"x1", "u"}, {"x2", "x2"}};
  spec.control_history_lags = {0, 2};
  spec.min_window = 6;
  f = expr::CompileModel(spec);
  REQUIRE(f->control_history() != nullptr);
  CHECK(f->control_history()->controls == std::vector<int>{1});
  CHECK(f->num_delays() == 6);
  WindowBuffer w(3, 6);
  w.block(0) << 1.0, 2.0, 3.0;
  Vector u(2), next(3);
  u << 0.5, -0.25;
  f->Next(w.view(), u, next, nullptr);
  CHECK(next[0] == 1.0 + kDt * 0.5);
  CHECK(next[2] == -0.25);  // p_v next = v_i
}

std::vector<ExpressionIssue> Issues(const ModelSpec& spec) {
  try {
    expr::CompileModel(spec);
  } catch (const ExpressionError& e) {
    return e.issues();
  }
  return {};
}

TEST_CASE("a delayed control: the errors", "[expr][dead][errors]") {
  ModelSpec spec = Base(ModelSpec::Kind::kOde);
  spec.equations = {{"x1", "x1 + lag(w, 1)"}, {"x2", "x2"}};
  spec.controls = {};
  auto issues = Issues(spec);
  REQUIRE(issues.size() == 1);
  CHECK(issues[0].column == 10);
  CHECK(issues[0].expected == "a state or a control as the first argument of lag()");
  CHECK(issues[0].found == "the unknown name 'w'");
  CHECK(issues[0].hint ==
        "the model declares no controls: a delayed control must be listed under controls");

  spec.controls = {"u", "v"};
  spec.equations[0].text = "x1 + delay(uu, 0.1)";
  issues = Issues(spec);
  REQUIRE(issues.size() == 1);
  CHECK(issues[0].found == "the unknown name 'uu'");
  CHECK(issues[0].hint == "did you mean 'u'?");  // the hint includes controls

  spec.equations[0].text = "x1 + delay(u, -0.1)";
  issues = Issues(spec);
  REQUIRE(issues.size() == 1);
  CHECK(issues[0].column == 15);
  CHECK(issues[0].expected == "a delay >= 0 (seconds)");
  CHECK(issues[0].found == "-0.1");

  spec.equations[0].text = "x1 + delay(u, h)";
  spec.parameters[0].value = 1e308;
  spec.equations[0].text = "x1 + delay(u, h*10)";
  issues = Issues(spec);
  REQUIRE(issues.size() == 1);
  CHECK(issues[0].expected == "a finite value");

  spec.equations[0].text = "x1 + lag(h, 1)";
  issues = Issues(spec);
  REQUIRE(issues.size() == 1);
  CHECK(issues[0].found == "the parameter 'h'");
}

}  // namespace
}  // namespace test
}  // namespace ddpd
