// SPDX-License-Identifier: BSD-3-Clause
// The augmented-Lagrangian outer loop on the paper CSTR with a state bound, built in C++ (the
// constraint compiled with the expression engine), before and apart from the config's
// constraints section.
#include <algorithm>
#include <catch2/catch.hpp>

#include "ddpd/config/load_problem.hpp"
#include "ddpd/expr/expression_cost.hpp"
#include "ddpd/solver/solver.hpp"

using namespace ddpd;

namespace {

Constraint StateBound(const Problem& p, const std::string& text, double sign) {
  expr::CostSpec spec;
  for (int s = 1; s <= p.state_dim(); ++s) spec.states.push_back("x" + std::to_string(s));
  for (int c = 1; c <= p.control_dim(); ++c) spec.controls.push_back("u" + std::to_string(c));
  spec.expression = text;
  spec.num_delays = p.num_delays();
  spec.dt = p.time_step;
  Constraint c;
  c.name = text;
  c.sign = sign;
  c.steps = ConstraintSteps::kStates;
  auto stage = expr::CompileCost(spec);
  spec.terminal = true;
  auto terminal = expr::CompileCost(spec);
  c.blocks = stage->gradient_blocks();
  c.reads_controls = stage->reads_controls();
  c.stage = stage;
  c.terminal = terminal;
  return c;
}

}  // namespace

// The bound binds (the unconstrained optimum has max x4 = 0.036 at tau = 0.5): the outer loop
// must end converged with the violation within tolerance, a higher J than the unconstrained
// optimum, multipliers >= 0 that are positive somewhere, and the stationarity of the
// Lagrangian at rounding level (1e-6: the converged cases measure 6e-10 to 5e-9).
TEST_CASE("paper CSTR with x4 <= 0.02 (and x2 <= 0.005) converges to a feasible point") {
  for (const char* delay : {"0.5", "1.0"})
    for (int pair = 0; pair < 2; ++pair) {
      CAPTURE(delay, pair);
      LoadedProblem loaded = LoadProblem(DDPD_SOURCE_DIR "/configs/cstr_paper.yaml",
                                         {std::string("model.delay=") + delay});
      Problem p = loaded.problem;
      const SolverOptions& o = loaded.solver_options;
      Solver plain(p, o);
      const SolveSummary free = plain.Solve(loaded.initial_controls);
      p.constraints.push_back(StateBound(p, "x4 - 0.02", 1.0));
      if (pair) p.constraints.push_back(StateBound(p, "x2 - 0.005", 1.0));
      Solver solver(p, o);
      const SolveSummary s = solver.Solve(loaded.initial_controls);
      CHECK(s.status == SolverStatus::kConverged);
      CHECK(s.constraint_violation <= o.constraints.tolerance);
      CHECK(s.outer_iterations > 1);
      CHECK(s.final_cost > free.final_cost);
      CHECK(s.stationarity <= 1e-6);
      REQUIRE(solver.constraints() != nullptr);
      const ConstraintTable& table = *solver.constraints();
      CHECK(table.multiplier.minCoeff() >= 0.0);
      CHECK(table.multiplier.col(0).maxCoeff() > 0.0);
      double x4max = -1e300;
      for (int i = 1; i <= p.horizon; ++i) x4max = std::max(x4max, solver.trajectory().state(i)[3]);
      CHECK(x4max <= 0.02 + o.constraints.tolerance);
      // The history's records are J of each iterate, numbered on across the outer iterations.
      CHECK(s.history.back().cost == s.final_cost);
      CHECK(static_cast<int>(s.history.size()) == s.iterations + 1);
      CHECK(s.history.back().outer_iteration == s.outer_iterations);
    }
}

// x1 starts at 0.15 and one Euler step of 0.05 s cannot take it to -10: no control can satisfy
// the bound at i = 1, so the outer loop must give up after max_outer outer iterations with a
// finite iterate and the worst violation located; the same bound soft is a penalty, never
// infeasible.
TEST_CASE("an unreachable state bound ends infeasible; soft, it is only a penalty") {
  LoadedProblem loaded = LoadProblem(DDPD_SOURCE_DIR "/configs/cstr_paper.yaml");
  Problem p = loaded.problem;
  SolverOptions o = loaded.solver_options;
  o.constraints.max_outer = 4;
  o.max_iterations = 1000;
  p.constraints.push_back(StateBound(p, "x1 + 10", 1.0));
  SECTION("hard") {
    Solver solver(p, o);
    const SolveSummary s = solver.Solve(loaded.initial_controls);
    CHECK(s.status == SolverStatus::kInfeasible);
    CHECK(s.reason == TerminationReason::kConstraintViolation);
    CHECK(s.outer_iterations == 4);
    CHECK(s.worst_constraint == 0);
    CHECK(s.worst_constraint_step >= 1);
    CHECK(s.constraint_violation > 9.0);
    CHECK(solver.trajectory().states.allFinite());
    CHECK(s.Message().find("hard constraint is still violated") != std::string::npos);
  }
  SECTION("soft l1") {
    p.constraints[0].soft = SoftPenalty::kL1;
    p.constraints[0].soft_weight = 0.01;
    Solver solver(p, o);
    const SolveSummary s = solver.Solve(loaded.initial_controls);
    CHECK(s.status != SolverStatus::kInfeasible);
    CHECK(s.constraint_violation == 0.0);                        // soft constraints are not counted
    CHECK(solver.constraints()->multiplier.maxCoeff() <= 0.01);  // capped at the weight
  }
}
