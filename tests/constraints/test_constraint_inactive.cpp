// SPDX-License-Identifier: BSD-3-Clause
// Constraints that never bind change nothing: a solve with inequalities that hold with a wide
// margin all along gives the bits of the same solve without them (trajectory, controls, policy,
// every iteration's record), in one outer iteration.

#include <catch2/catch.hpp>

#include "constraint_builders.hpp"
#include "ddpd/solver/solver.hpp"
#include "test_helpers.hpp"

namespace ddpd {
namespace test {
namespace {

struct Run {
  Trajectory trajectory;
  Policy policy;
  SolveSummary summary;
  std::vector<IterationRecord> records;
};

Run SolveRecorded(const Problem& problem, const SolverOptions& options) {
  Solver solver(problem, options);
  Run run;
  run.summary = solver.Solve(Matrix::Zero(problem.control_dim(), problem.horizon),
                             [&](const IterationRecord& r) { run.records.push_back(r); });
  run.trajectory = solver.trajectory();
  run.policy = solver.policy();
  return run;
}

TEST_CASE("paper CSTR: constraints that never bind give the unconstrained solve's bits",
          "[constraints][cstr]") {
  const int delay_steps = GENERATE(10, 20);
  const double box = GENERATE(0.0, 0.5);
  const Method method = GENERATE(Method::kDdp, Method::kIlqr);
  INFO("tau = " << 0.05 * delay_steps << ", box " << box << ", method " << ToString(method));
  Problem plain = MakeCstrProblem(delay_steps);
  if (box > 0) {
    plain.control_bounds.lower = Vector::Constant(2, -box);
    plain.control_bounds.upper = Vector::Constant(2, box);
  }
  Problem constrained = plain;
  // |x|, |u| stay below 2 on every one of these solves: each g is below -998 everywhere.
  constrained.constraints = {
      ExpressionConstraint(plain, "x1 - 1e3", ConstraintSteps::kStates),
      ExpressionConstraint(plain, "x4 + 1e3", ConstraintSteps::kStates, ConstraintType::kInequality,
                           -1.0),  // x4 >= -1e3
      ExpressionConstraint(plain, "u1 - x2 - 1e3", ConstraintSteps::kControls),
      ExpressionConstraint(plain, "x3 - 1e3", ConstraintSteps::kTerminal),
  };
  SolverOptions options;
  options.method = method;
  const Run a = SolveRecorded(plain, options), b = SolveRecorded(constrained, options);
  INFO("unconstrained: " << a.summary.Message() << "; constrained: " << b.summary.Message());

  CHECK(b.summary.status == a.summary.status);
  CHECK(b.summary.reason == a.summary.reason);
  CHECK(b.summary.iterations == a.summary.iterations);
  CHECK(b.summary.final_cost == a.summary.final_cost);
  CHECK(b.summary.stationarity == a.summary.stationarity);
  CHECK(b.summary.outer_iterations == 1);
  CHECK(b.summary.constraint_violation == 0);
  CHECK(b.trajectory.states == a.trajectory.states);
  CHECK(b.trajectory.controls == a.trajectory.controls);
  CHECK(b.policy.feedforward == a.policy.feedforward);
  CHECK(b.policy.control_gradient == a.policy.control_gradient);
  bool gains_equal = true;
  for (int i = 0; i < plain.horizon; ++i)
    gains_equal = gains_equal && b.policy.gains[i] == a.policy.gains[i];
  CHECK(gains_equal);
  REQUIRE(b.records.size() == a.records.size());
  for (size_t it = 0; it < a.records.size(); ++it) {
    INFO("iteration " << it);
    CHECK(b.records[it].cost == a.records[it].cost);
    CHECK(b.records[it].expected_reduction == a.records[it].expected_reduction);
    CHECK(b.records[it].alpha == a.records[it].alpha);
    CHECK(b.records[it].mu == a.records[it].mu);
    CHECK(b.records[it].backward_passes == a.records[it].backward_passes);
    CHECK(b.records[it].line_search_trials == a.records[it].line_search_trials);
  }
}

}  // namespace
}  // namespace test
}  // namespace ddpd
