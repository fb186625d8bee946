// SPDX-License-Identifier: BSD-3-Clause
// A Newton step that fails is a rejected step, never a number: on dx/dt = x^2 + u with
// implicit Euler at dt = 0.1 the step solves 0.1 y^2 - y + c = 0, c = x + 0.1 u, which has a
// real root only for c <= 2.5. Past it (and at a too small iteration limit) the step's outputs
// are NaN; the solver's rollouts reject such a step (the initial rollout ends the solve with
// no_finite_solution, the line search tries a shorter step) and the simulator counts the sample
// as diverged and writes no NaN.

#include <catch2/catch.hpp>
#include <cmath>
#include <limits>

#include "ddpd/expr/expression_cost.hpp"
#include "ddpd/expr/implicit_dynamics.hpp"
#include "ddpd/output/simulation_writer.hpp"
#include "ddpd/sim/monte_carlo.hpp"
#include "ddpd/solver/rollout.hpp"
#include "ddpd/solver/solver.hpp"

namespace ddpd {
namespace {

using expr::ModelSpec;

ModelSpec QuadraticSpec(int max_iterations = 20) {
  ModelSpec spec;
  spec.kind = ModelSpec::Kind::kOde;
  spec.method = ModelSpec::Method::kImplicitEuler;
  spec.dt = 0.1;
  spec.states = {"x"};
  spec.controls = {"u"};
  spec.equations = {{"x", "x^2 + u"}};
  spec.newton_max_iterations = max_iterations;
  return spec;
}

// The root Newton finds from the predictor (the branch through y = 0 at c = 0).
double Root(double c) { return (1 - std::sqrt(1 - 0.4 * c)) / 0.2; }

Problem MakeProblem(double x0, double target, int horizon) {
  Problem p;
  p.dynamics = expr::CompileModel(QuadraticSpec());
  expr::CostSpec cost;
  cost.states = {"x"};
  cost.controls = {"u"};
  cost.expression = "(x - " + std::to_string(target) + ")^2 + 0.01*u^2";
  p.stage_cost = expr::CompileCost(cost);
  cost.terminal = true;
  cost.expression = "(x - " + std::to_string(target) + ")^2";
  p.terminal_cost = expr::CompileCost(cost);
  p.horizon = horizon;
  p.time_step = 0.1;
  p.initial_history = Matrix::Constant(1, 1, x0);
  return p;
}

TEST_CASE("a failed Newton step gives NaN outputs, a converged one the root",
          "[expr][implicit][newton]") {
  const auto f = expr::CompileModel(QuadraticSpec());
  auto scratch = f->CreateScratch();
  Matrix window(1, 1);
  Vector u = Vector::Zero(1), y(1);
  Matrix jac(1, 2), hess(2, 2);
  const Vector lambda = Vector::Ones(1);

  window(0, 0) = 1.0;  // c = 1: a root exists
  f->Next(WindowView(window.data(), 1, 0), u, y, scratch.get());
  CHECK(std::abs(y[0] - Root(1.0)) < 1e-14);
  CHECK(expr::ImplicitDynamics::LastIterations(*scratch) >= 3);

  window(0, 0) = 3.0;  // c = 3: none, Newton wanders until its limit or overflows
  f->Next(WindowView(window.data(), 1, 0), u, y, scratch.get());
  CHECK(std::isnan(y[0]));
  CHECK(expr::ImplicitDynamics::LastIterations(*scratch) == -1);
  f->Jacobian(WindowView(window.data(), 1, 0), u, jac, scratch.get());
  f->HessianContraction(WindowView(window.data(), 1, 0), u, lambda, hess, scratch.get());
  CHECK(jac.array().isNaN().all());
  CHECK(hess.array().isNaN().all());

  // One iteration cannot meet the tolerance on a curved g: refused, not returned half-solved.
  const auto once = expr::CompileModel(QuadraticSpec(1));
  window(0, 0) = 1.0;
  once->Next(WindowView(window.data(), 1, 0), u, y, nullptr);
  CHECK(std::isnan(y[0]));
}

TEST_CASE("a Newton failure in the initial rollout ends the solve with no finite solution",
          "[expr][implicit][newton]") {
  const Problem p = MakeProblem(3.0, 0.0, 10);
  Trajectory traj(p);
  traj.SetHistory(p.initial_history);
  traj.controls = Matrix::Zero(1, p.horizon);
  RolloutWorkspace ws(p);
  CHECK(!RolloutOpenLoop(p, traj, ws));
  Solver solver(p, SolverOptions{});
  const SolveSummary s = solver.Solve(Matrix::Zero(1, p.horizon));
  CHECK(s.status == SolverStatus::kNoFiniteSolution);
}

TEST_CASE("steps into the region without a Newton root are rejected by the line search",
          "[expr][implicit][newton]") {
  // The target 10 lies beyond the largest reachable state (y = 5 at c = 2.5): the optimiser
  // pushes the controls up to the edge, and the full steps that cross it fail.
  const Problem p = MakeProblem(0.0, 10.0, 20);
  SolverOptions options;
  options.max_iterations = 60;
  Solver solver(p, options);
  const SolveSummary s = solver.Solve(Matrix::Zero(1, p.horizon));
  INFO(s.Message() << ", J = " << s.final_cost << ", " << s.iterations << " iterations");
  CHECK(s.status != SolverStatus::kNoFiniteSolution);
  CHECK(std::isfinite(s.final_cost));
  CHECK(s.final_cost < s.initial_cost);
  CHECK(solver.trajectory().states.allFinite());
  CHECK(solver.trajectory().controls.allFinite());
  int rejected = 0;
  for (const auto& r : s.history) rejected += r.line_search_trials - (r.accepted ? 1 : 0);
  INFO("rejected trials " << rejected);
  CHECK(rejected > 0);
  // Every kept step is inside the region: c = x_i + 0.1 u_i <= 2.5 along the trajectory.
  for (int i = 0; i < p.horizon; ++i)
    CHECK(solver.trajectory().states(0, i) + 0.1 * solver.trajectory().controls(0, i) <= 2.5);
}

TEST_CASE("simulate: a Newton failure stops the sample as diverged, no NaN written",
          "[expr][implicit][newton]") {
  const Problem plant = MakeProblem(0.0, 0.0, 6);
  ClosedLoopPolicy policy;
  policy.nominal_states = Matrix::Zero(1, 7);
  policy.nominal_controls = Matrix::Constant(1, 6, 5.0);  // c = x + 0.5 grows past 2.5
  policy.gains.assign(6, Matrix::Zero(1, 1));
  SimulationOptions options;
  options.threads = 1;
  const auto samples = SimulatePolicy(plant, policy, options);
  REQUIRE(samples.size() == 1);
  CHECK(samples[0].diverged);
  CHECK(samples[0].steps_completed < 6);
  const std::string csv =
      io::SamplesCsv(plant, 1, [&](size_t s) -> const SampleOutcome& { return samples[s]; });
  INFO(csv);
  CHECK(csv.find("nan") == std::string::npos);
  CHECK(csv.find("inf") == std::string::npos);
}

}  // namespace
}  // namespace ddpd
