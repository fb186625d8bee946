// SPDX-License-Identifier: BSD-3-Clause
// A constrained Solve is re-entrant as a plain one is (solver.hpp): solving again on the same
// Solver, after a solve of another problem instance or of the same, gives the bits of a fresh
// Solver, outer iterations and multipliers included.

#include <catch2/catch.hpp>

#include "constraint_builders.hpp"
#include "ddpd/solver/solver.hpp"
#include "test_helpers.hpp"

namespace ddpd {
namespace test {
namespace {

TEST_CASE("a second constrained Solve on one Solver gives a fresh Solver's bits",
          "[constraints][reentrant]") {
  const Method method = GENERATE(Method::kDdp, Method::kIlqr);
  INFO("method " << ToString(method));
  Problem problem = MakeCstrProblem(10);
  problem.constraints = {ExpressionConstraint(problem, "x4 - 0.02", ConstraintSteps::kStates)};
  SolverOptions options;
  options.method = method;
  const Matrix u0 = Matrix::Zero(2, problem.horizon);
  Matrix other = problem.initial_history;
  other.row(3).setConstant(0.01);  // another history first: x4 starts nearer its bound

  Solver fresh(problem, options);
  const SolveSummary expected = fresh.Solve(u0);
  Solver reused(problem, options);
  reused.Solve(other, u0);
  const SolveSummary again = reused.Solve(u0);
  INFO("fresh: " << expected.Message() << ", outer " << expected.outer_iterations
                 << "; reused: " << again.Message() << ", outer " << again.outer_iterations);
  CHECK(again.iterations == expected.iterations);
  CHECK(again.outer_iterations == expected.outer_iterations);
  CHECK(again.final_cost == expected.final_cost);
  const bool same_controls = reused.trajectory().controls == fresh.trajectory().controls;
  const bool same_multipliers = reused.constraints()->multiplier == fresh.constraints()->multiplier;
  CHECK(same_controls);
  CHECK(same_multipliers);
  REQUIRE(again.history.size() == expected.history.size());
  for (size_t it = 0; it < expected.history.size(); ++it) {
    INFO("record " << it);
    CHECK(again.history[it].mu == expected.history[it].mu);
    CHECK(again.history[it].cost == expected.history[it].cost);
  }
}

}  // namespace
}  // namespace test
}  // namespace ddpd
