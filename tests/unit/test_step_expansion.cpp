// SPDX-License-Identifier: BSD-3-Clause
// The line search's step expansion (LineSearchOptions::max_alpha, LineSearch::ExpandStep): after
// the full step alpha = 1 is accepted, 2, 4, ... are tried while each lowers the cost further.
// Checked against rollouts of our own, and for what it must leave alone.

#include <catch2/catch.hpp>
#include <vector>

#include "ddpd/solver/rollout.hpp"
#include "ddpd/solver/solver.hpp"
#include "test_helpers.hpp"

namespace ddpd {
namespace test {
namespace {

// The first iteration's policy, computed the way iteration 1 computes it: a solve with no
// iterations computes the policy of the initial trajectory starting from the same mu_0 and
// factor, so its passes are iteration 1's passes.
struct FirstIteration {
  Trajectory nominal;
  Policy policy;
};

FirstIteration PolicyAtStart(const Problem& problem, const SolverOptions& options,
                             const Matrix& u0) {
  SolverOptions none = options;
  none.max_iterations = 0;
  Solver solver(problem, none);
  solver.Solve(u0);
  REQUIRE(solver.policy_matches_trajectory());
  return {solver.trajectory(), solver.policy()};
}

TEST_CASE(
    "expansion takes the doubled steps while each is cheaper, and stops at the first that is not",
    "[line_search]") {
  // The paper CSTR from zero controls: mu must climb to ~2e4 before full DDP's Q~_uu factors,
  // so the first step is much shorter than the cost allows (docs/performance.md, "Fewer backward
  // passes").
  const Problem problem = MakeCstrProblem(10);
  const Matrix u0 = Matrix::Zero(2, problem.horizon);
  SolverOptions options;
  options.line_search.max_alpha = 1024;  // far beyond where the cost turns: the stop rule decides
  const FirstIteration first = PolicyAtStart(problem, options, u0);

  // Our own greedy walk over 1, 2, 4, ... with plain rollouts.
  RolloutWorkspace ws(problem);
  Trajectory trial(problem);
  trial.SetHistory(problem.initial_history);
  std::vector<double> costs;
  double expected_alpha = 0, expected_cost = 0;
  for (double alpha = 1; alpha <= options.line_search.max_alpha; alpha *= 2) {
    const bool finite = RolloutClosedLoop(problem, first.nominal, first.policy, alpha, trial, ws);
    if (!finite || (!costs.empty() && !(trial.cost < costs.back()))) break;
    costs.push_back(trial.cost);
    expected_alpha = alpha;
    expected_cost = trial.cost;
  }
  // Both rules are exercised: at least one doubling is taken, and the walk stops before the
  // limit because a doubled step no longer lowers the cost.
  REQUIRE(expected_alpha >= 2);
  REQUIRE(expected_alpha < options.line_search.max_alpha);

  SolverOptions one = options;
  one.max_iterations = 1;
  Solver solver(problem, one);
  const SolveSummary s = solver.Solve(u0);
  REQUIRE(s.history.size() == 2);
  const IterationRecord& r = s.history[1];
  CHECK(r.accepted);
  CHECK(r.alpha == expected_alpha);
  // The same rollout at the same alpha from the same policy: the same bits.
  CHECK(r.cost == expected_cost);
  CHECK(r.actual_reduction == first.nominal.cost - expected_cost);
  // alpha = 1, then one rollout per doubling tried (the last one rejected).
  CHECK(r.line_search_trials == static_cast<int>(costs.size()) + 1);

  // max_alpha itself is a step the walk may take: with the limit at the greedy choice, the walk
  // ends there without trying (and rejecting) one more.
  one.line_search.max_alpha = expected_alpha;
  Solver limited(problem, one);
  const SolveSummary limited_summary = limited.Solve(u0);
  REQUIRE(limited_summary.history.size() == 2);
  const IterationRecord& at_limit = limited_summary.history[1];
  CHECK(at_limit.alpha == expected_alpha);
  CHECK(at_limit.cost == expected_cost);
  CHECK(at_limit.line_search_trials == static_cast<int>(costs.size()));
}

TEST_CASE("only the full step is expanded: a list that starts below 1 is left as it is",
          "[line_search]") {
  const Problem problem = MakeCstrProblem(10);
  SolverOptions options;
  options.line_search.alphas = {0.5, 0.25, 0.125};
  options.line_search.max_alpha = 4;
  options.max_iterations = 30;
  Solver solver(problem, options);
  const SolveSummary s = solver.Solve(Matrix::Zero(2, problem.horizon));
  int accepted = 0;
  for (const auto& r : s.history) {
    CHECK(r.alpha <= 0.5);
    CHECK(r.line_search_trials <= 3);
    accepted += r.accepted && r.alpha > 0;
  }
  CHECK(accepted > 5);  // the checks above looked at real steps
}

TEST_CASE("max_alpha = 1 never tries a step longer than the list's", "[line_search]") {
  const Problem problem = MakeCstrProblem(10);
  SolverOptions options;
  options.line_search.max_alpha = 1;
  Solver solver(problem, options);
  const SolveSummary s = solver.Solve(Matrix::Zero(2, problem.horizon));
  REQUIRE(s.status == SolverStatus::kConverged);
  for (const auto& r : s.history) {
    CHECK(r.alpha <= 1.0);
    CHECK(r.line_search_trials <= static_cast<int>(options.line_search.alphas.size()));
  }
}

TEST_CASE("with and without expansion the paper CSTR reaches the same optimum", "[line_search]") {
  // The same local minimum to the cost tolerance (1e-12 relative; measured 9e-16), in fewer
  // backward passes (measured 20 against 38): the count is deterministic, and fewer passes is
  // the point of the expansion.
  const Problem problem = MakeCstrProblem(10);
  const Matrix u0 = Matrix::Zero(2, problem.horizon);
  SolverOptions off;
  off.line_search.max_alpha = 1;
  Solver with(problem, SolverOptions{}), without(problem, off);
  const SolveSummary a = with.Solve(u0), b = without.Solve(u0);
  REQUIRE(a.status == SolverStatus::kConverged);
  REQUIRE(b.status == SolverStatus::kConverged);
  CHECK(std::abs(a.final_cost - b.final_cost) <= 1e-12 * b.final_cost);
  auto passes = [](const SolveSummary& s) {
    int total = 0;
    for (const auto& r : s.history) total += r.backward_passes;
    return total;
  };
  CHECK(passes(a) < passes(b));
  bool expanded = false;
  for (const auto& r : a.history) expanded = expanded || r.alpha > 1;
  CHECK(expanded);
}

TEST_CASE("with control bounds the expansion keeps the optimum, for every max_alpha",
          "[line_search][box]") {
  // A doubled step is clamped into the box; one that clamps more controls than the full step is
  // not taken. Without that rule (only "not while the nominal is at a bound"), |u| <= 0.5 ended
  // at J = 7.447 for max_alpha = 8 and the asymmetric box at 8.00 for max_alpha = 2, against
  // 2.4765 and 2.7513 (measured). With it, the same J as without expansion to 1.8e-15 relative;
  // 1e-12 is the cost tolerance.
  struct Box {
    Vector lower, upper;
  };
  const Box boxes[] = {{Vector::Constant(2, -0.5), Vector::Constant(2, 0.5)},
                       {(Vector(2) << -0.2, -1.0).finished(), (Vector(2) << 1.0, 0.25).finished()}};
  for (const Box& box : boxes) {
    Problem problem = MakeCstrProblem(10);
    problem.control_bounds.lower = box.lower;
    problem.control_bounds.upper = box.upper;
    const Matrix u0 = Matrix::Zero(2, problem.horizon);
    SolverOptions off;
    off.line_search.max_alpha = 1;
    Solver reference_solver(problem, off);
    const SolveSummary reference = reference_solver.Solve(u0);
    REQUIRE(reference.status == SolverStatus::kConverged);
    for (double max_alpha : {2.0, 4.0, 8.0}) {
      INFO("box [" << box.lower.transpose() << "] .. [" << box.upper.transpose() << "], max_alpha "
                   << max_alpha);
      SolverOptions options;
      options.line_search.max_alpha = max_alpha;
      Solver solver(problem, options);
      const SolveSummary s = solver.Solve(u0);
      CHECK(s.status == SolverStatus::kConverged);
      CHECK(std::abs(s.final_cost - reference.final_cost) <= 1e-12 * reference.final_cost);
    }
  }
}

TEST_CASE("no step is expanded while a control sits at a bound", "[line_search][box]") {
  // The paper CSTR with -0.2 <= u_1 <= 1, -1 <= u_2 <= 0.25: bounds bind in some iterations and
  // not in others, and in some of the binding ones a doubled step would be cheaper. This fails
  // with both bound rules of ExpandStep dropped (checked); with only the nominal rule dropped the
  // clamp rule still keeps these steps out here, and test_io_step_expansion's cart-pole catches it.
  Problem problem = MakeCstrProblem(10);
  problem.control_bounds.lower = (Vector(2) << -0.2, -1.0).finished();
  problem.control_bounds.upper = (Vector(2) << 1.0, 0.25).finished();
  Solver solver(problem, SolverOptions{});
  // The callback runs for the initial record (iteration 0) and after each iteration, and then
  // sees the trajectory the next iteration starts from.
  std::vector<bool> binds_after;
  std::vector<double> alphas;
  const SolveSummary s =
      solver.Solve(Matrix::Zero(2, problem.horizon), [&](const IterationRecord& r) {
        REQUIRE(r.iteration == static_cast<int>(alphas.size()));
        alphas.push_back(r.alpha);
        binds_after.push_back(problem.control_bounds.CountActive(solver.trajectory().controls) > 0);
      });
  REQUIRE(s.status == SolverStatus::kConverged);
  int binding = 0, expanded = 0;
  for (size_t i = 1; i < alphas.size(); ++i) {
    if (binds_after[i - 1]) {
      ++binding;
      CHECK(alphas[i] <= 1.0);
    } else if (alphas[i] > 1) {
      ++expanded;
    }
  }
  // Both branches happen in this solve, so the check above is not vacuous.
  CHECK(binding > 0);
  CHECK(expanded > 0);
}

}  // namespace
}  // namespace test
}  // namespace ddpd
