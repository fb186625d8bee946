// SPDX-License-Identifier: BSD-3-Clause
// The dense augmented-state backend against the structured one on constrained problems whose
// constraints read a lag of a state (so their gradients' outer products couple two window
// blocks): the same iterates, outer iteration by outer iteration, and the same multipliers.
//
// Tolerances as in reference/test_backends_agree.cpp: the two passes sum in different orders,
// so iterates differ by rounding, which a stable problem keeps at that level (the linear one
// below: measured in the comment at its check) and the open-loop unstable CSTR grows along the
// horizon and the iterations (1e-11 .. 1e-10 in its first iterations, 1e-6 after 30).

#include <catch2/catch.hpp>

#include "constraint_builders.hpp"
#include "ddpd/expr/expression_dynamics.hpp"
#include "ddpd/solver/solver.hpp"
#include "expression_models.hpp"
#include "test_helpers.hpp"

namespace ddpd {
namespace test {
namespace {

struct Run {
  Trajectory trajectory;
  ConstraintTable table;
  SolveSummary summary;
  std::vector<IterationRecord> records;
};

Run SolveWith(const Problem& problem, SolverOptions options, Backend backend) {
  options.backend = backend;
  Solver solver(problem, options);
  Run run;
  run.summary = solver.Solve(Matrix::Zero(problem.control_dim(), problem.horizon),
                             [&](const IterationRecord& r) { run.records.push_back(r); });
  run.trajectory = solver.trajectory();
  REQUIRE(solver.constraints() != nullptr);
  run.table = *solver.constraints();
  return run;
}

// Records 0..count-1 (all when count < 0) agree to tolerance, decisions exactly.
void CheckSameRecords(const Run& s, const Run& d, int count, double tolerance) {
  const size_t compare = count < 0 ? s.records.size() : std::min<size_t>(count, s.records.size());
  REQUIRE(d.records.size() >= compare);
  for (size_t it = 0; it < compare; ++it) {
    const IterationRecord &a = s.records[it], &b = d.records[it];
    INFO("record " << it << " (outer " << a.outer_iteration << "): J structured " << a.cost
                   << ", dense " << b.cost << "; violation " << a.constraint_violation << ", "
                   << b.constraint_violation);
    CHECK(RelativeDifference(b.cost, a.cost) < tolerance);
    // A change of J: compared on J's scale (at an outer iteration's last inner one it is at
    // rounding level, where its relative difference means nothing).
    CHECK(std::abs(b.expected_reduction - a.expected_reduction) <
          tolerance * std::max(std::abs(a.expected_reduction), std::abs(a.cost)));
    CHECK(std::abs(b.constraint_violation - a.constraint_violation) <
          tolerance * (1 + std::abs(a.constraint_violation)));
    CHECK(b.outer_iteration == a.outer_iteration);
    CHECK(b.penalty == a.penalty);
    CHECK(b.accepted == a.accepted);
    CHECK(b.alpha == a.alpha);
    CHECK(b.mu == a.mu);
    CHECK(b.backward_passes == a.backward_passes);
  }
}

// The linear example of docs/expressions.md (p_{i+1} = p + 0.1 v, v_{i+1} = v + 0.1 (u -
// 0.5 p_{i-3})) driven from p = 1 to 0 with p falling at most 0.02 per step, a lag in the
// constraint: lag(p, 1) - p <= 0.02, and a terminal equality on v.
Problem LinearWithRateLimit() {
  Problem p;
  p.dynamics = expr::CompileModel(LinearDiscreteSpec());
  p.state_names = {"p", "v"};
  p.control_names = {"u"};
  p.horizon = 40;
  p.time_step = 0.1;
  p.initial_history = Matrix::Zero(2, p.num_delays() + 1);
  p.initial_history.row(0).setOnes();
  p.stage_cost = ExpressionCostIn(p, "p^2 + 0.1*v^2 + 0.05*u^2", false, true);
  p.terminal_cost = ExpressionCostIn(p, "10*p^2 + v^2", true, true);
  p.constraints = {
      ExpressionConstraint(p, "lag(p, 1) - p - 0.02", ConstraintSteps::kStates,
                           ConstraintType::kInequality, 1.0, true),
      ExpressionConstraint(p, "v", ConstraintSteps::kTerminal, ConstraintType::kEquality, 1.0,
                           true),
  };
  return p;
}

TEST_CASE("a constrained linear problem with a lag in the constraint: backends agree",
          "[constraints][backends]") {
  const Problem problem = LinearWithRateLimit();
  REQUIRE(problem.constraints[0].blocks == std::vector<int>{0, 1});
  SolverOptions options;
  const Run s = SolveWith(problem, options, Backend::kStructured);
  const Run d = SolveWith(problem, options, Backend::kDense);
  INFO("structured: " << s.summary.Message() << ", outer " << s.summary.outer_iterations);
  INFO("dense:      " << d.summary.Message() << ", outer " << d.summary.outer_iterations);
  CHECK(s.summary.status == SolverStatus::kConverged);
  CHECK(s.summary.outer_iterations >= 2);  // the constraint binds: multipliers move
  CHECK(d.records.size() == s.records.size());
  CHECK(d.summary.outer_iterations == s.summary.outer_iterations);
  // A stable linear model: rounding differences stay at their level (measured: J 3e-15 relative,
  // controls 1.2e-14, multipliers 2.4e-14).
  CheckSameRecords(s, d, -1, 1e-9);
  CHECK(RelativeDifference(d.trajectory.controls, s.trajectory.controls) < 1e-9);
  CHECK(RelativeDifference(d.table.multiplier, s.table.multiplier) < 1e-9);
  // Some step binds, with a multiplier well above rounding.
  CHECK(s.table.multiplier.col(0).maxCoeff() > 1e-3);
}

TEST_CASE("the CSTR as an expression model with a lagged state bound: backends agree",
          "[constraints][backends][cstr]") {
  // x1 falls at most 0.006 per step (its first step, fixed by the history, falls 0.0047; the
  // bound binds later, with multipliers up to 1.9).
  Problem p;
  p.dynamics = expr::CompileModel(CstrOdeSpec(0.05, 0.5, expr::ModelSpec::Method::kEuler));
  p.state_names = {"x1", "x2", "x3", "x4"};
  p.control_names = {"u1", "u2"};
  p.horizon = 100;
  p.time_step = 0.05;
  Vector x0(4);
  x0 << 0.15, -0.03, 0.1, 0.0;
  p.initial_history = x0.replicate(1, p.num_delays() + 1);
  p.stage_cost =
      ExpressionCostIn(p, "x1^2 + x2^2 + x3^2 + x4^2 + 0.1*u1^2 + 0.1*u2^2", false, true);
  p.terminal_cost = ExpressionCostIn(p, "x1^2 + x2^2 + x3^2 + x4^2", true, true);
  p.constraints = {ExpressionConstraint(p, "lag(x1, 1) - x1 - 0.006", ConstraintSteps::kStates,
                                        ConstraintType::kInequality, 1.0, true)};
  SolverOptions options;
  const Run s = SolveWith(p, options, Backend::kStructured);
  const Run d = SolveWith(p, options, Backend::kDense);
  INFO("structured: " << s.summary.Message() << ", outer " << s.summary.outer_iterations);
  INFO("dense:      " << d.summary.Message() << ", outer " << d.summary.outer_iterations);
  CHECK(s.summary.status == SolverStatus::kConverged);
  CHECK(d.summary.status == SolverStatus::kConverged);
  // Every record, the controls and the multipliers to 1e-9 (measured: 3e-15, 9e-15 and 7e-13:
  // this solve's 23 iterations stay short of where the CSTR's rounding grows, see the header).
  CheckSameRecords(s, d, -1, 1e-9);
  CHECK(d.records.size() == s.records.size());
  CHECK(RelativeDifference(d.summary.final_cost, s.summary.final_cost) < 1e-9);
  CHECK(RelativeDifference(d.trajectory.controls, s.trajectory.controls) < 1e-9);
  CHECK(RelativeDifference(d.table.multiplier, s.table.multiplier) < 1e-9);
  CHECK(s.summary.constraint_violation <= options.constraints.tolerance);
  CHECK(d.summary.constraint_violation <= options.constraints.tolerance);
  INFO("largest g " << s.table.value.maxCoeff() << ", largest multiplier "
                    << s.table.multiplier.maxCoeff());
  CHECK(s.summary.outer_iterations >= 2);
  CHECK(s.table.multiplier.maxCoeff() > 1e-3);  // the bound binds
}

}  // namespace
}  // namespace test
}  // namespace ddpd
