// SPDX-License-Identifier: BSD-3-Clause
// Expression costs that read the window (lag(), delay() of states, and of controls the model
// carries): every derivative block, first and second order, against central differences; and
// a quadratic penalty on lags solved by the structured solver to the same J as the same problem
// written with a hand-augmented state (there the cost is separable and takes the old path).

#include <catch2/catch.hpp>
#include <iomanip>
#include <string>

#include "cost_derivative_checks.hpp"
#include "ddpd/expr/expression_cost.hpp"
#include "ddpd/expr/expression_dynamics.hpp"
#include "ddpd/solver/solver.hpp"
#include "test_helpers.hpp"

namespace ddpd {
namespace test {
namespace {

TEST_CASE("expression costs with lags: every block matches central differences",
          "[expr][cost][lags]") {
  expr::CostSpec spec;
  spec.states = {"a", "b"};
  spec.controls = {"u", "w"};
  spec.num_delays = 3;
  spec.dt = 0.5;
  const int n = 2, k = 3;
  std::mt19937 rng(41);

  SECTION("stage") {
    // Block pairs (0,1) and (0,2); u with blocks 1 and 3; block 3 itself linear (no L_33).
    spec.expression =
        "(a - lag(a, 1))^2*b + sin(lag(b, 2)*a) + u*lag(a, 1) + w^2*lag(b, 3) + "
        "exp(0.1*delay(a, 1.0)*lag(b, 2)) + 0.5*u^2 + w*a";
    const auto cost = expr::CompileCost(spec);
    const CostCoupling& c = cost->coupling();
    CHECK(c.state_pairs == std::vector<std::pair<int, int>>{{0, 1}, {0, 2}});
    CHECK(c.control_blocks == std::vector<int>{1, 3});
    CHECK(cost->HasStateHessianBlock(0));
    CHECK(cost->HasStateHessianBlock(1));
    CHECK(cost->HasStateHessianBlock(2));
    CHECK(!cost->HasStateHessianBlock(3));
    CheckAgainstDifferences(*cost, n, 2, k, rng);
  }
  SECTION("terminal") {
    spec.terminal = true;
    spec.expression =
        "cosh(a - lag(a, 1)) + lag(b, 3)^2*b + (a - 2*lag(a, 1) + lag(a, 2))^2 + lag(b, 1)";
    const auto cost = expr::CompileCost(spec);
    const CostCoupling& c = cost->coupling();
    CHECK(c.state_pairs == std::vector<std::pair<int, int>>{{0, 1}, {0, 2}, {0, 3}, {1, 2}});
    CHECK(c.control_blocks.empty());
    for (int j = 0; j <= k; ++j) CHECK(cost->HasStateHessianBlock(j));
    CheckAgainstDifferences(*cost, n, 0, k, rng);
  }
  SECTION("past controls the model carries") {
    // u carried to lag 3 (states 2 at lags 0..2 hold u_{i-1..i-3}), w to lag 1 (state 3).
    spec.control_history = {2, {0, 1}, {3, 1}};
    spec.expression =
        "(u - lag(u, 1))^2 + 2*(lag(u, 1) - lag(u, 3))^2*a + w*lag(w, 1) + lag(u, 2)*lag(b, 1) + "
        "cosh(lag(w, 1) - u)";
    const auto cost = expr::CompileCost(spec);
    const CostCoupling& c = cost->coupling();
    // p_u at lags 0 and 2 couple (and with a); p_u at lag 1 with b at lag 1 is block 1's own.
    CHECK(c.state_pairs == std::vector<std::pair<int, int>>{{0, 2}});
    CHECK(c.control_blocks.empty());  // every past control sits in block <= 2, u with block 0 only
    CHECK(cost->HasStateHessianBlock(1));
    CheckAgainstDifferences(*cost, 4, 2, k, rng);
  }
  SECTION("a cost that does not read t") {
    // The time symbol is made by the compiler; the tables must not be sized before it.
    spec.terminal = true;
    spec.expression = "10*a^2 + b^2";
    const auto cost = expr::CompileCost(spec);
    WindowBuffer w(n, k);
    w.storage.setConstant(1.0);
    w.block(0) << 2, 4;
    CostDerivatives d;
    d.Resize(n, 0, k + 1);
    cost->Derivatives(w.view(), Vector(), d, nullptr);
    CHECK(d.state_gradient(0, 0) == 40.0);
    CHECK(d.state_gradient(1, 0) == 8.0);
    CHECK(d.state_hessian(0, 0) == 20.0);
    CHECK(d.state_hessian(1, 1) == 2.0);
    CHECK(!cost->uses_time());
  }
  SECTION("a cost without lags stays separable") {
    spec.expression = "a^2*b + u*w + sin(a)*u";
    const auto cost = expr::CompileCost(spec);
    CHECK(cost->coupling().empty());
    CHECK(cost->HasStateHessianBlock(0));
    CHECK(!cost->HasStateHessianBlock(1));
    CheckAgainstDifferences(*cost, n, 2, k, rng);
  }
}

TEST_CASE("delay(x, seconds) in a cost is lag(x, seconds / dt)", "[expr][cost][lags]") {
  expr::CostSpec spec;
  spec.states = {"a"};
  spec.controls = {"u"};
  spec.num_delays = 4;
  spec.dt = 0.25;
  spec.expression = "(a - delay(a, 0.75))^2 + u^2";
  const auto by_delay = expr::CompileCost(spec);
  spec.expression = "(a - lag(a, 3))^2 + u^2";
  const auto by_lag = expr::CompileCost(spec);
  std::mt19937 rng(3);
  WindowBuffer w(1, 4);
  w.storage = RandomMatrix(rng, 1, 5);
  const Vector u = RandomVector(rng, 1);
  CHECK(by_delay->Value(w.view(), u, nullptr) == by_lag->Value(w.view(), u, nullptr));
  CHECK(by_delay->coupling().state_pairs == std::vector<std::pair<int, int>>{{0, 3}});
}

// ---------------------------------------------------------------------------------------------
// A linear model x_{i+1} = A_0 x_i + A_1 x_{i-1} + B u_i with a velocity-proxy penalty
// (x - lag(x, 1))^2 is LQ in the window; written with the hand-augmented state z = (x, y),
// y_i = x_{i-1}, and k = 0, it is the same problem with a separable cost. Both are solved by the
// structured solver (iLQR: exact on an LQ problem) to the same J.

TEST_CASE("a velocity penalty on the window solves to the hand-augmented problem's J",
          "[expr][cost][lags][lq]") {
  std::mt19937 rng(12);
  const int n = 2, m = 1, horizon = 40;
  const LinearQuadraticData d = MakeLinearQuadratic(rng, n, m, 1, horizon, CostWindow::kCurrent);
  std::vector<std::string> x = {"x1", "x2"}, y = {"y1", "y2"};
  const auto cost = [&](bool augmented, bool terminal) {
    expr::CostSpec spec;
    spec.states = augmented ? std::vector<std::string>{"x1", "x2", "y1", "y2"} : x;
    spec.controls = {"u1"};
    spec.num_delays = augmented ? 0 : 1;
    spec.terminal = terminal;
    std::string e;
    for (int r = 0; r < n; ++r) {
      const std::string past = augmented ? y[r] : "lag(" + x[r] + ", 1)";
      e += (r ? " + " : "") + std::string(terminal ? "5" : "3") + "*(" + x[r] + " - " + past +
           ")^2 + 0.5*(" + x[r] + " - 0.3)^2";
    }
    if (!terminal) e += " + 0.2*u1^2 + 0.4*u1*" + std::string(augmented ? "y1" : "lag(x1, 1)");
    spec.expression = e;
    return expr::CompileCost(spec);
  };
  Problem windowed;
  windowed.dynamics = std::make_shared<LinearDelayedDynamics>(d.lags, d.input, Vector::Zero(n));
  windowed.stage_cost = cost(false, false);
  windowed.terminal_cost = cost(false, true);
  windowed.horizon = horizon;
  windowed.time_step = 0.1;
  windowed.initial_history = d.history;
  REQUIRE(!windowed.stage_cost->coupling().empty());

  Problem augmented;
  Matrix a = Matrix::Zero(2 * n, 2 * n), b = Matrix::Zero(2 * n, m);
  a.topLeftCorner(n, n) = d.lags[0];
  a.topRightCorner(n, n) = d.lags[1];
  a.bottomLeftCorner(n, n).setIdentity();
  b.topRows(n) = d.input;
  augmented.dynamics =
      std::make_shared<LinearDelayedDynamics>(std::vector<Matrix>{a}, b, Vector::Zero(2 * n));
  augmented.stage_cost = cost(true, false);
  augmented.terminal_cost = cost(true, true);
  REQUIRE(augmented.stage_cost->coupling().empty());
  augmented.horizon = horizon;
  augmented.time_step = 0.1;
  augmented.initial_history.resize(2 * n, 1);
  augmented.initial_history << d.history.col(0), d.history.col(1);

  SolverOptions options;
  options.method = Method::kIlqr;
  const SolveSummary windowed_run = Solver(windowed, options).Solve(Matrix::Zero(m, horizon));
  const SolveSummary augmented_run = Solver(augmented, options).Solve(Matrix::Zero(m, horizon));
  INFO(std::setprecision(17) << "windowed J " << windowed_run.final_cost << " ("
                             << windowed_run.Message() << "), augmented J "
                             << augmented_run.final_cost);
  CHECK(windowed_run.status == SolverStatus::kConverged);
  CHECK(augmented_run.status == SolverStatus::kConverged);
  // The same quadratic minimised by the same Newton step, in two summation orders: a few ulps of
  // J per step over 40 steps, far below 1e-12.
  CHECK(RelativeDifference(windowed_run.final_cost, augmented_run.final_cost) < 1e-12);
  // And the penalty changed the answer (it is not trivially satisfied).
  CHECK(windowed_run.final_cost > 1e-3);
}

// A rate penalty on a carried control: (u - lag(u, 1))^2 + (lag(u, 1) - lag(u, 2))^2 on the
// linear discrete example, whose window then carries u_{i-1}, u_{i-2} as the state p at lags 0
// and 1 (the second term couples blocks 0 and 1). The hand-augmented form has states p1, p2
// with p1' = u, p2' = p1 and the separable cost (u - p1)^2 + (p1 - p2)^2.
TEST_CASE("a rate penalty on past controls solves to the hand-augmented problem's J",
          "[expr][cost][lags][lq]") {
  const int horizon = 50;
  expr::ModelSpec model;
  model.kind = expr::ModelSpec::Kind::kDiscrete;
  model.states = {"x1", "x2"};
  model.controls = {"u"};
  model.equations = {{"x1", "x1 + 0.1*x2"}, {"x2", "0.95*x2 + 0.05*lag(x1, 1) + 0.1*u"}};
  model.control_history_lags = {2};
  const auto windowed_model = expr::CompileModel(model);
  REQUIRE(windowed_model->control_history());
  REQUIRE(windowed_model->state_dim() == 3);
  REQUIRE(windowed_model->num_delays() == 1);

  expr::ModelSpec hand = model;
  hand.states = {"x1", "x2", "p1", "p2"};
  hand.equations.push_back({"p1", "u"});
  hand.equations.push_back({"p2", "p1"});
  hand.control_history_lags.clear();
  const auto hand_model = expr::CompileModel(hand);
  REQUIRE(hand_model->num_delays() == 1);

  const auto cost = [&](bool by_hand, bool terminal) {
    expr::CostSpec spec;
    spec.states = by_hand ? hand.states : model.states;
    spec.controls = {"u"};
    spec.num_delays = 1;
    spec.terminal = terminal;
    if (!by_hand) spec.control_history = *windowed_model->control_history();
    const std::string p1 = by_hand ? "p1" : "lag(u, 1)", p2 = by_hand ? "p2" : "lag(u, 2)";
    // A terminal cost has no controls, current or past.
    spec.expression = terminal ? std::string("10*x1^2 + x2^2")
                               : "x1^2 + 0.1*x2^2 + 0.01*u^2 + 0.5*(u - " + p1 + ")^2 + 2*(" + p1 +
                                     " - " + p2 + ")^2 + 0.1*x1*" + p2;
    return expr::CompileCost(spec);
  };
  Problem windowed;
  windowed.dynamics = windowed_model;
  windowed.stage_cost = cost(false, false);
  windowed.terminal_cost = cost(false, true);
  windowed.horizon = horizon;
  windowed.time_step = 1;
  // x_0 = x_{-1} = (1, 0); u_{-1} = 0.3, u_{-2} = -0.2 (block 0 holds u_{-1}, block 1 u_{-2}).
  windowed.initial_history.resize(3, 2);
  windowed.initial_history << 1, 1, 0, 0, 0.3, -0.2;
  REQUIRE(windowed.stage_cost->coupling().state_pairs == std::vector<std::pair<int, int>>{{0, 1}});

  Problem augmented = windowed;
  augmented.dynamics = hand_model;
  augmented.stage_cost = cost(true, false);
  augmented.terminal_cost = cost(true, true);
  REQUIRE(augmented.stage_cost->coupling().empty());
  // p1 = u_{i-1}, p2 = u_{i-2} at time 0; at time -1 p1 = u_{-2} and p2 = u_{-3} (never read).
  augmented.initial_history.resize(4, 2);
  augmented.initial_history << 1, 1, 0, 0, 0.3, -0.2, -0.2, -0.2;

  SolverOptions options;
  options.method = Method::kIlqr;
  const SolveSummary a = Solver(windowed, options).Solve(Matrix::Zero(1, horizon));
  const SolveSummary b = Solver(augmented, options).Solve(Matrix::Zero(1, horizon));
  INFO(std::setprecision(17) << "windowed J " << a.final_cost << " (" << a.Message()
                             << "), augmented J " << b.final_cost);
  CHECK(a.status == SolverStatus::kConverged);
  CHECK(b.status == SolverStatus::kConverged);
  // As above: one Newton step on the same quadratic, in other summation orders.
  CHECK(RelativeDifference(a.final_cost, b.final_cost) < 1e-12);
  CHECK(a.final_cost > 1e-3);
}

}  // namespace
}  // namespace test
}  // namespace ddpd
