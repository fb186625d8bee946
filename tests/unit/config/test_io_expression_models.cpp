// SPDX-License-Identifier: BSD-3-Clause
// The shipped expression-model configs (model.type ode | discrete, cost.type expression) read
// through the I/O layer and solved: they reproduce the built-in models they restate, converge to
// their measured costs on both backends, and model.parameters sweep with --set.

#include <catch2/catch.hpp>
#include <cmath>
#include <string>
#include <vector>

#include "ddpd/config/problem_config.hpp"
#include "ddpd/config/registry/problem_builder.hpp"
#include "ddpd/solver/solver.hpp"

using namespace ddpd;
using namespace ddpd::io;

namespace {

std::string Config(const std::string& name) {
  return std::string(DDPD_SOURCE_DIR) + "/configs/" + name;
}

struct Solved {
  SolveSummary summary;
  Matrix states, controls;
  std::vector<int> active_blocks;
  int k = 0;
};

Solved SolveConfig(const std::string& name, const std::vector<std::string>& sets = {}) {
  std::vector<Override> overrides;
  for (const auto& s : sets) overrides.push_back(ParseOverride(s));
  const ProblemConfig config = LoadProblemConfig(Config(name), overrides);
  const Problem problem = BuildProblem(config);
  Solver solver(problem, config.solver);
  Solved out;
  out.summary = solver.Solve(BuildInitialControls(config));
  out.states = solver.trajectory().states;
  out.controls = solver.trajectory().controls;
  out.active_blocks = problem.dynamics->active_blocks();
  out.k = problem.dynamics->num_delays();
  INFO(name << ": " << out.summary.Message() << ", J = " << out.summary.final_cost);
  CHECK(out.summary.status == SolverStatus::kConverged);
  return out;
}

double RelativeDifference(double a, double b) {
  return std::abs(a - b) / std::max(std::abs(a), std::abs(b));
}

}  // namespace

TEST_CASE("cstr_paper_expression.yaml reproduces the built-in cstr_paper.yaml") {
  const Solved builtin = SolveConfig("cstr_paper.yaml");
  const Solved expression = SolveConfig("cstr_paper_expression.yaml");
  CHECK(expression.k == builtin.k);
  CHECK(expression.active_blocks == builtin.active_blocks);
  CHECK(expression.summary.iterations == builtin.summary.iterations);
  const double difference =
      RelativeDifference(expression.summary.final_cost, builtin.summary.final_cost);
  INFO("J: built-in " << builtin.summary.final_cost << ", expression "
                      << expression.summary.final_cost << ", relative difference " << difference);
  // The same Euler map evaluated in another operation order (the flat program vs the C++
  // model): per-step differences are a few ulp, and the converged J is a minimum, so first-order
  // changes in the iterate cancel; 1e-12 leaves room above round-off (measured 1.8e-16, x86-64).
  CHECK(difference <= 1e-12);
  CHECK((expression.states - builtin.states).lpNorm<Eigen::Infinity>() <= 1e-10);  // same reason
}

TEST_CASE("linear_delayed_discrete.yaml matches type: linear to round-off") {
  const Solved linear = SolveConfig("linear_delayed.yaml");
  const Solved discrete = SolveConfig("linear_delayed_discrete.yaml");
  CHECK(discrete.k == 1);
  CHECK(discrete.active_blocks == std::vector<int>{0, 1});
  CHECK(discrete.summary.iterations == linear.summary.iterations);
  // One linear solve of the same LQ problem whose entries differ by the order of a few
  // additions: the results agree to a few ulp of their size (J ~ 3.3, states ~ 1; measured
  // 3.5e-15 on the trajectory).
  CHECK(RelativeDifference(discrete.summary.final_cost, linear.summary.final_cost) <= 1e-13);
  REQUIRE(discrete.states.cols() == linear.states.cols());
  CHECK((discrete.states - linear.states).lpNorm<Eigen::Infinity>() <= 1e-13);
  CHECK((discrete.controls - linear.controls).lpNorm<Eigen::Infinity>() <=
        1e-13 * linear.controls.lpNorm<Eigen::Infinity>());
}

TEST_CASE("the example expression configs converge to their measured costs on both backends") {
  struct Example {
    std::string config;
    double measured_cost;  // converged J from `ddpd solve CONFIG` (structured), equal under dense
    int k;
    std::vector<int> active_blocks;
  };
  const std::vector<Example> examples = {
      // Two transport delays, 0.6 s and 1.5 s at dt = 0.05 s (Euler): lags 12 and 30.
      {"heated_tanks_transport.yaml", 265.4113255584549, 30, {0, 12, 30}},
      // rk4 with a 4-day incubation at dt = 0.5 day: the interpolated delay uses lags 7 and 8.
      {"sir_incubation_rk4.yaml", 7.867782578772663, 8, {0, 7, 8}},
      {"linear_delayed_discrete.yaml", 3.3239277326762595, 1, {0, 1}},
  };
  for (const Example& e : examples) {
    SECTION(e.config) {
      const Solved structured = SolveConfig(e.config);
      CHECK(structured.k == e.k);
      CHECK(structured.active_blocks == e.active_blocks);
      // Regression check: the cost tolerance is 1e-12, so a rerun lands within round-off of the
      // measured value; 1e-9 relative fails only if the model, its derivatives or the solver
      // changed, not on another compiler's rounding.
      CHECK(structured.summary.final_cost == Approx(e.measured_cost).epsilon(1e-9));
      const Solved dense = SolveConfig(e.config, {"solver.backend=dense"});
      // The dense backend computes the same iterates on the stacked state (docs/algorithm.md,
      // "Backward pass"); only the summation order of the stacked products differs.
      CHECK(dense.summary.final_cost == Approx(structured.summary.final_cost).epsilon(1e-9));
      CHECK(dense.summary.iterations == structured.summary.iterations);
    }
  }
}

TEST_CASE("cstr_paper_expression.yaml: model.parameters.tau set with --set sweeps the delay") {
  const Solved expression = SolveConfig("cstr_paper_expression.yaml", {"model.parameters.tau=0.3"});
  CHECK(expression.k == 6);  // 0.3 s / 0.05 s
  CHECK(expression.active_blocks == std::vector<int>{0, 6});
  // The built-in at the same delay: the same problem, so the same solution (reason as above).
  const Solved builtin = SolveConfig("cstr_paper.yaml", {"model.delay=0.3"});
  CHECK(expression.summary.iterations == builtin.summary.iterations);
  CHECK(RelativeDifference(expression.summary.final_cost, builtin.summary.final_cost) <= 1e-12);
  // and another problem than at tau = 0.5 (J = 2.44339009231126, docs/getting-started.md): the
  // override is used.
  CHECK(std::abs(expression.summary.final_cost - 2.44339009231126) > 0.1);
}

TEST_CASE("t in an expression model is the time of each step in the solver's rollout") {
  // x_{i+1} = x_i + dt cos(t_i) + u: the open-loop rollout of u = 0 is x_i = sum_{l<i} dt cos(l
  // dt), summed here in the same order, so the states agree to the last bit or two (1e-15).
  const std::string yaml = R"(model:
  type: discrete
  dt: 0.1
  states: [x]
  controls: [u]
  equations: {x: x + 0.1*cos(t) + u}
initial_state: [0]
horizon: 30
cost: {type: expression, stage: "x^2 + 0.1*u^2 + 0*t", terminal: "(x - sin(t))^2"}
solver: {max_iterations: 0}
)";
  const ProblemConfig config = ParseProblemConfig(yaml, "t.yaml");
  const Problem problem = BuildProblem(config);
  Solver solver(problem, config.solver);
  solver.Solve(Matrix::Zero(1, 30));
  double x = 0;
  for (int i = 0; i < 30; ++i) {
    CHECK(std::abs(solver.trajectory().state(i)[0] - x) < 1e-15);
    x += 0.1 * std::cos(i * 0.1);
  }
}

TEST_CASE("an expression model whose rollout is not finite is reported, never written") {
  // log of a negative number from the first step: status no finite solution (exit 3), no output.
  const std::string yaml = R"(model:
  type: discrete
  states: [x]
  controls: [u]
  equations: {x: log(x - 10) + u}
initial_state: [1]
horizon: 5
cost: {state_weight: 1, control_weight: 1, terminal_weight: 1}
)";
  const ProblemConfig config = ParseProblemConfig(yaml, "nan.yaml");
  const Problem problem = BuildProblem(config);
  Solver solver(problem, config.solver);
  CHECK(solver.Solve(Matrix::Zero(1, 5)).status == SolverStatus::kNoFiniteSolution);
}
