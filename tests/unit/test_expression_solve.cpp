// SPDX-License-Identifier: BSD-3-Clause
// The paper's CSTR written as an expression ode (euler) solved by the Solver: the same
// iterations and J as the built-in EulerDiscretization(TwoStageCstr) with the cost of
// configs/cstr_paper.yaml (P = I, R = 0.1 I, terminal P, history window, x0 = [0.15, -0.03,
// 0.1, 0], N = 100, full DDP with line search and state regularisation). The timing of the
// same pair is in bench_expression (not a pass/fail test).

#include <catch2/catch.hpp>

#include "ddpd/solver/solver.hpp"
#include "expression_models.hpp"
#include "test_helpers.hpp"

namespace ddpd {
namespace test {
namespace {

TEST_CASE("CSTR as an expression ode: same iterations and J as the built-in model",
          "[expr][solve][cstr]") {
  for (int k : {0, 10}) {
    INFO("k = " << k);
    const Problem builtin = MakeCstrProblem(k);
    Problem mine = builtin;
    mine.dynamics =
        expr::CompileModel(CstrOdeSpec(0.05, 0.05 * k, expr::ModelSpec::Method::kEuler));
    const SolverOptions
        options;  // the config's: ddp, structured, backtracking, state regularisation
    const Matrix u0 = Matrix::Zero(2, builtin.horizon);
    Solver a(builtin, options), b(mine, options);
    const SolveSummary sa = a.Solve(u0), sb = b.Solve(u0);
    INFO("built-in: " << sa.Message() << ", " << sa.iterations
                      << " iterations, J = " << sa.final_cost);
    INFO("expression: " << sb.Message() << ", " << sb.iterations
                        << " iterations, J = " << sb.final_cost);
    CHECK(sa.status == sb.status);
    CHECK(sa.iterations == sb.iterations);
    // The models agree to ~1e-15 per step (test_expression_derivatives); DDP from the same start
    // then follows the same iterates up to that rounding, and converges to the same J.
    CHECK(RelativeDifference(sb.final_cost, sa.final_cost) < 1e-12);
    CHECK(RelativeDifference(b.trajectory().controls, a.trajectory().controls) < 1e-8);
    REQUIRE(sa.history.size() == sb.history.size());
    for (size_t i = 0; i < sa.history.size(); ++i)
      CHECK(RelativeDifference(sb.history[i].cost, sa.history[i].cost) < 1e-10);
  }
}

TEST_CASE("CSTR with an expression cost equal to the quadratic one: same J",
          "[expr][solve][cstr]") {
  // cost.window current: L = 1/2 |x|^2 + 0.05 |u|^2, terminal 1/2 |x|^2.
  const int k = 10;
  const Problem builtin = MakeCstrProblem(k, 100, 0.05, CostWindow::kCurrent);
  Problem mine = builtin;
  mine.dynamics = expr::CompileModel(CstrOdeSpec(0.05, 0.5, expr::ModelSpec::Method::kEuler));
  expr::CostSpec cost;
  cost.states = {"x1", "x2", "x3", "x4"};
  cost.controls = {"u1", "u2"};
  cost.num_delays = k;
  cost.expression = "0.5*(x1^2 + x2^2 + x3^2 + x4^2) + 0.05*(u1^2 + u2^2)";
  mine.stage_cost = expr::CompileCost(cost);
  cost.terminal = true;
  cost.expression = "0.5*(x1^2 + x2^2 + x3^2 + x4^2)";
  mine.terminal_cost = expr::CompileCost(cost);
  const Matrix u0 = Matrix::Zero(2, builtin.horizon);
  Solver a(builtin, SolverOptions{}), b(mine, SolverOptions{});
  const SolveSummary sa = a.Solve(u0), sb = b.Solve(u0);
  INFO("built-in J = " << sa.final_cost << " in " << sa.iterations
                       << ", expression J = " << sb.final_cost << " in " << sb.iterations);
  CHECK(sa.iterations == sb.iterations);
  CHECK(RelativeDifference(sb.final_cost, sa.final_cost) < 1e-12);  // as above
}

}  // namespace
}  // namespace test
}  // namespace ddpd
