// SPDX-License-Identifier: BSD-3-Clause
// solver.time_limit: a solve that runs out of time ends with status time_limit and returns its
// last accepted iterate, an exact rollout of its own controls; a limit that is never reached
// changes nothing; the constrained outer loop shares one limit among its inner solves.

#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>

#include "ddpd/expr/expression_cost.hpp"
#include "ddpd/solver/solver.hpp"
#include "test_helpers.hpp"

namespace ddpd {
namespace test {
namespace {

// The states x_1..x_N that controls give from the problem's history, by the model alone.
Matrix RollOut(const Problem& p, const Matrix& controls) {
  Trajectory t(p);
  t.controls = controls;
  const auto scratch = p.dynamics->CreateScratch();
  for (int i = 0; i < p.horizon; ++i)
    p.dynamics->Next(t.window(i), t.controls.col(i), t.state(i + 1), scratch.get());
  return t.states;
}

}  // namespace

// 1e-12 s has passed after any iteration: the solve stops after its first one, which on the
// paper CSTR from zeros is accepted (J 119.5 -> 117.6), so the result is a real iterate.
TEST_CASE("a time limit ends the solve with its last iterate, a rollout of its controls",
          "[solver][time_limit]") {
  const Problem problem = MakeCstrProblem(10);
  SolverOptions options;
  options.time_limit = 1e-12;
  Solver solver(problem, options);
  const SolveSummary s = solver.Solve(Matrix::Zero(2, problem.horizon));
  CHECK(s.status == SolverStatus::kTimeLimit);
  CHECK(s.reason == TerminationReason::kTimeLimit);
  CHECK(s.iterations == 1);
  CHECK(s.final_cost < s.initial_cost);
  CHECK(std::isfinite(s.final_cost));
  CHECK(SameBits(RollOut(problem, solver.trajectory().controls), solver.trajectory().states));
  CHECK(s.Message().find("time limit of 1e-12 s") != std::string::npos);
}

TEST_CASE("a time limit that is not reached changes nothing", "[solver][time_limit]") {
  const Problem problem = MakeCstrProblem(10);
  SolverOptions options;
  Solver plain(problem, options);
  const SolveSummary a = plain.Solve(Matrix::Zero(2, problem.horizon));
  options.time_limit = 1e6;
  Solver limited(problem, options);
  const SolveSummary b = limited.Solve(Matrix::Zero(2, problem.horizon));
  CHECK(a.status == SolverStatus::kConverged);
  CHECK(b.status == a.status);
  CHECK(b.iterations == a.iterations);
  CHECK(SameBits(plain.trajectory().states, limited.trajectory().states));
  CHECK(SameBits(plain.trajectory().controls, limited.trajectory().controls));
}

TEST_CASE("the constrained outer loop stops at the time limit too", "[solver][time_limit]") {
  Problem problem = MakeCstrProblem(10);
  expr::CostSpec spec;
  spec.states = {"x1", "x2", "x3", "x4"};
  spec.controls = {"u1", "u2"};
  spec.num_delays = 10;
  spec.expression = "x4 - 0.02";
  Constraint c;
  c.name = "x4 <= 0.02";
  const auto stage = expr::CompileCost(spec);
  spec.terminal = true;
  c.stage = stage;
  c.terminal = expr::CompileCost(spec);
  c.blocks = stage->gradient_blocks();
  problem.constraints.push_back(c);
  SolverOptions options;
  options.time_limit = 1e-12;
  Solver solver(problem, options);
  const SolveSummary s = solver.Solve(Matrix::Zero(2, problem.horizon));
  CHECK(s.status == SolverStatus::kTimeLimit);
  CHECK(s.outer_iterations == 1);
  CHECK(s.iterations == 1);
  CHECK(SameBits(RollOut(problem, solver.trajectory().controls), solver.trajectory().states));
}

}  // namespace test
}  // namespace ddpd
