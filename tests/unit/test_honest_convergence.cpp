// SPDX-License-Identifier: BSD-3-Clause
// What a solve reports about its own result: the exact gradient of J (an unregularised adjoint
// pass, src/ddpd/solver/stationarity.hpp) against central differences of J, the projected
// stationarity measure on a box, and the bound on backward-pass restarts in one iteration.

#include <catch2/catch.hpp>

#include "ddpd/solver/solver.hpp"
#include "ddpd/solver/stationarity.hpp"
#include "test_helpers.hpp"

namespace ddpd {
namespace test {
namespace {

// dJ/du by central differences of the library's own J (open-loop rollouts).
Matrix CentralDifferenceGradient(const Problem& problem, const Matrix& controls, double h) {
  Matrix g(controls.rows(), controls.cols());
  for (Eigen::Index i = 0; i < controls.cols(); ++i)
    for (Eigen::Index c = 0; c < controls.rows(); ++c) {
      Matrix plus = controls, minus = controls;
      plus(c, i) += h;
      minus(c, i) -= h;
      g(c, i) =
          (RolloutControls(problem, plus).cost - RolloutControls(problem, minus).cost) / (2 * h);
    }
  return g;
}

struct GradientCase {
  const char* name;
  Problem problem;
  Matrix controls;
};

TEST_CASE("the adjoint gradient equals central differences of J on delayed problems",
          "[stationarity]") {
  std::mt19937 rng(71);
  std::vector<GradientCase> cases;
  // The paper CSTR (k = 10, active blocks {0, 10}, history window cost) at small random controls,
  // where Euler is stable (dt (1 + e^(25 x2 / (x2 + 2))) < 0.2) and J is smooth.
  cases.push_back({"cstr k=10", MakeCstrProblem(10, 30), 0.1 * RandomMatrix(rng, 2, 30)});
  // Linear-quadratic, k = 3 with an inactive middle lag and a history window; and the current
  // window with block 0 inactive (a pure delay).
  LinearQuadraticData lq = MakeLinearQuadratic(rng, 3, 2, 3, 12, CostWindow::kHistory, {1});
  cases.push_back({"lq k=3 history", lq.problem, RandomMatrix(rng, 2, 12)});
  LinearQuadraticData delay = MakeLinearQuadratic(rng, 3, 2, 3, 12, CostWindow::kCurrent, {0});
  cases.push_back({"lq k=3 pure delay", delay.problem, RandomMatrix(rng, 2, 12)});
  for (const GradientCase& c : cases) {
    INFO(c.name);
    const Trajectory traj = RolloutControls(c.problem, c.controls);
    FinalChecks checks(c.problem);
    const Matrix adjoint = checks.Gradient(traj, JacobiansAlong(c.problem, traj));
    // h = 1e-5: truncation h^2 |J'''| ~ 1e-10 and rounding eps |J| / h ~ 1e-10 for J = O(10),
    // against gradients of O(0.1..10); a lost lag term or a wrong block is O(1) of the gradient.
    const Matrix numeric = CentralDifferenceGradient(c.problem, c.controls, 1e-5);
    const double error = RelativeDifference(adjoint, numeric);
    INFO("max |g| = " << numeric.cwiseAbs().maxCoeff() << ", relative error " << error);
    CHECK(error < 1e-6);
  }
}

TEST_CASE("stationarity projects the exact gradient onto the box", "[stationarity][box]") {
  std::mt19937 rng(72);
  Problem problem = MakeCstrProblem(10, 30);
  const Matrix free = 0.1 * RandomMatrix(rng, 2, 30);
  const Trajectory traj_free = RolloutControls(problem, free);
  FinalChecks unbounded(problem);
  const Matrix g = unbounded.Gradient(traj_free, JacobiansAlong(problem, traj_free));
  CHECK(unbounded.Stationarity(traj_free) ==
        Approx(g.cwiseAbs().maxCoeff() / (1 + traj_free.cost)).epsilon(1e-15));

  // A box whose bounds hold a few controls exactly: at a lower bound a positive gradient (the
  // descent direction points outwards) counts 0, a negative one counts; the reverse at an upper.
  problem.control_bounds.lower = Vector::Constant(2, -0.05);
  problem.control_bounds.upper = Vector::Constant(2, 0.05);
  Matrix boxed = free;
  problem.control_bounds.Clip(boxed);
  const Trajectory traj = RolloutControls(problem, boxed);
  FinalChecks checks(problem);
  const Matrix grad = checks.Gradient(traj, JacobiansAlong(problem, traj));
  // The gradient itself ignores the box: central differences as in the test above.
  CHECK(RelativeDifference(grad, CentralDifferenceGradient(problem, boxed, 1e-5)) < 1e-6);
  double expected = 0;
  int outward = 0;
  for (int i = 0; i < 30; ++i)
    for (int c = 0; c < 2; ++c) {
      double p = grad(c, i);
      if (boxed(c, i) == -0.05) p = std::min(p, 0.0);
      if (boxed(c, i) == 0.05) p = std::max(p, 0.0);
      if (p != grad(c, i)) ++outward;
      expected = std::max(expected, std::abs(p));
    }
  REQUIRE(outward > 0);  // the case has components the projection removes
  CHECK(checks.Stationarity(traj) == Approx(expected / (1 + traj.cost)).epsilon(1e-15));
}

TEST_CASE("a solve reports the exact stationarity at its result", "[stationarity]") {
  // The summary's stationarity is the adjoint's at the returned trajectory, for bounded and
  // unbounded solves alike, and kkt_residual is the same number.
  Problem problem = MakeCstrProblem(10, 40);
  const bool bounded = GENERATE(false, true);
  if (bounded) {
    problem.control_bounds.lower = Vector::Constant(2, -0.5);
    problem.control_bounds.upper = Vector::Constant(2, 0.5);
  }
  Solver solver(problem, SolverOptions());
  const SolveSummary summary = solver.Solve(Matrix::Zero(2, 40));
  INFO(summary.Message());
  FinalChecks checks(problem);
  checks.Gradient(solver.trajectory(), JacobiansAlong(problem, solver.trajectory()));
  CHECK(summary.stationarity == checks.Stationarity(solver.trajectory()));
  CHECK(summary.kkt_residual == summary.stationarity);
  if (summary.status == SolverStatus::kConverged)
    CHECK(summary.stationarity <= SolverOptions().stationarity_tolerance);
}

// x_{i+1} = 0.5 x_i: the control acts on nothing, and its weight is negative, so that Q_uu = R
// < 0 whatever the state regularisation's mu (Q~_uu = Q_uu + mu f_u^T f_u, f_u = 0).
Problem UnfixableProblem() {
  Problem p;
  p.dynamics = std::make_shared<LinearDelayedDynamics>(
      std::vector<Matrix>{0.5 * Matrix::Identity(1, 1)}, Matrix::Zero(1, 1), Vector::Zero(1));
  p.stage_cost = std::make_shared<QuadraticWindowCost>(
      Matrix::Identity(1, 1), -Matrix::Identity(1, 1), Vector::Zero(1), CostWindow::kCurrent, 0);
  p.terminal_cost = std::make_shared<QuadraticWindowCost>(Matrix::Identity(1, 1), Matrix(0, 0),
                                                          Vector::Zero(1), CostWindow::kCurrent, 0);
  p.horizon = 5;
  p.time_step = 0.1;
  p.initial_history = Matrix::Ones(1, 1);
  return p;
}

TEST_CASE("backward-pass restarts are bounded in one iteration", "[regularization]") {
  SolverOptions options;
  options.regularization.factor = RegularizationOptions::kMinFactor;  // the slowest allowed
  options.regularization.max = 1e300;  // far beyond what kMaxRestarts restarts reach
  Solver solver(UnfixableProblem(), options);
  const SolveSummary summary = solver.Solve(Matrix::Zero(1, 5));
  INFO(summary.Message());
  CHECK(summary.status == SolverStatus::kStalled);
  CHECK(summary.reason == TerminationReason::kRestartLimit);
  REQUIRE(summary.history.size() == 2);
  CHECK(summary.history[1].backward_passes == RegularizationOptions::kMaxRestarts + 1);
}

TEST_CASE("regularization factors too close to 1 are refused", "[regularization]") {
  SolverOptions options;
  options.regularization.factor = 1.0000000000000002;  // > 1, and never reached mu_max
  CHECK_THROWS_WITH(Solver(UnfixableProblem(), options),
                    Catch::Contains("regularization.factor") && Catch::Contains(">= 1.01"));
  options.regularization.factor = RegularizationOptions::kMinFactor;
  CHECK_NOTHROW(Solver(UnfixableProblem(), options));
}

}  // namespace
}  // namespace test
}  // namespace ddpd
