// SPDX-License-Identifier: BSD-3-Clause
// Solver::Solve is re-entrant: a second Solve on the same Solver (also from another initial
// history) gives exactly the bits of a fresh Solver, and the iteration callback can stop it.

#include <catch2/catch.hpp>
#include <cstring>

#include "ddpd/models/delayed_rnn.hpp"
#include "ddpd/solver/solver.hpp"
#include "test_helpers.hpp"

namespace ddpd {
namespace test {
namespace {

// Everything a solve returns except wall-clock times.
struct Result {
  SolveSummary summary;
  Trajectory trajectory;
  Policy policy;
  bool policy_matches = false;
};

Result Take(Solver& solver, const SolveSummary& summary) {
  return {summary, solver.trajectory(), solver.policy(), solver.policy_matches_trajectory()};
}

void CheckSameBits(const Result& a, const Result& b) {
  CHECK(a.summary.status == b.summary.status);
  CHECK(a.summary.reason == b.summary.reason);
  CHECK(a.summary.iterations == b.summary.iterations);
  CHECK(SameBits(a.summary.initial_cost, b.summary.initial_cost));
  CHECK(SameBits(a.summary.final_cost, b.summary.final_cost));
  REQUIRE(a.summary.history.size() == b.summary.history.size());
  for (size_t r = 0; r < a.summary.history.size(); ++r) {
    const IterationRecord &x = a.summary.history[r], &y = b.summary.history[r];
    INFO("record " << r);
    CHECK(SameBits(x.cost, y.cost));
    CHECK(SameBits(x.expected_reduction, y.expected_reduction));
    CHECK(SameBits(x.actual_reduction, y.actual_reduction));
    CHECK(SameBits(x.alpha, y.alpha));
    CHECK(SameBits(x.mu, y.mu));
    CHECK(SameBits(x.step_norm, y.step_norm));
    CHECK(x.accepted == y.accepted);
    CHECK(x.backward_passes == y.backward_passes);
    CHECK(x.line_search_trials == y.line_search_trials);
  }
  CHECK(SameBits(a.trajectory.states, b.trajectory.states));
  CHECK(SameBits(a.trajectory.controls, b.trajectory.controls));
  CHECK(SameBits(a.trajectory.cost, b.trajectory.cost));
  CHECK(SameBits(a.policy.feedforward, b.policy.feedforward));
  REQUIRE(a.policy.gains.size() == b.policy.gains.size());
  for (size_t i = 0; i < a.policy.gains.size(); ++i)
    CHECK(SameBits(a.policy.gains[i], b.policy.gains[i]));
  CHECK(a.policy_matches == b.policy_matches);
}

Result Fresh(const Problem& problem, const SolverOptions& options, const Matrix& history,
             const Matrix& controls) {
  Solver solver(problem, options);
  const SolveSummary summary = solver.Solve(history, controls);
  return Take(solver, summary);
}

// Another history for the CSTR: each lag moved differently, so the history is not constant.
Matrix OtherHistory(const Problem& problem) {
  Matrix h = problem.initial_history;
  for (int j = 0; j < h.cols(); ++j) h.col(j) *= 1.0 - 0.02 * j;
  h(0, 0) += 0.01;
  return h;
}

TEST_CASE("solving twice on one Solver gives the bits of two fresh solvers",
          "[solver][reentrant]") {
  const Problem problem = MakeCstrProblem(10);
  const Matrix u0 = Matrix::Zero(2, problem.horizon);
  const Matrix u1 = Matrix::Constant(2, problem.horizon, 0.05);
  const Matrix other = OtherHistory(problem);
  REQUIRE(!SameBits(other, problem.initial_history));
  for (Method method : {Method::kDdp, Method::kIlqr}) {
    for (Backend backend : {Backend::kStructured, Backend::kDense}) {
      INFO("method " << ToString(method) << ", backend " << ToString(backend));
      SolverOptions options;
      options.method = method;
      options.backend = backend;
      options.max_iterations = backend == Backend::kDense ? 8 : 100;  // dense is slow
      const Result first = Fresh(problem, options, problem.initial_history, u0);
      const Result second = Fresh(problem, options, other, u1);
      // The two problems differ, so equal bits below cannot come from a solver that ignores
      // its arguments.
      REQUIRE(!SameBits(first.trajectory.states, second.trajectory.states));

      Solver solver(problem, options);
      const SolveSummary a = solver.Solve(u0);  // the convenience: the problem's history
      CheckSameBits(Take(solver, a), first);
      const SolveSummary b = solver.Solve(other, u1);
      CheckSameBits(Take(solver, b), second);
      const SolveSummary c = solver.Solve(problem.initial_history, u0);  // and back again
      CheckSameBits(Take(solver, c), first);
    }
  }
}

TEST_CASE("re-entrant Solve on a delayed RNN (long-n path) gives fresh-solver bits",
          "[solver][reentrant][rnn]") {
  std::mt19937 rng(7);
  const int n = 10, k = 2, m = 1, horizon = 12;
  Problem problem;
  problem.dynamics = std::make_shared<DelayedRnnDynamics>(RandomRnn(rng, n, 2, k, m));
  problem.stage_cost =
      std::make_shared<QuadraticWindowCost>(Matrix::Identity(n, n), 0.1 * Matrix::Identity(m, m),
                                            Vector::Zero(n), CostWindow::kCurrent, k);
  problem.terminal_cost = std::make_shared<QuadraticWindowCost>(
      Matrix::Identity(n, n), Matrix(0, 0), Vector::Zero(n), CostWindow::kCurrent, k);
  problem.horizon = horizon;
  problem.time_step = 0.02;
  problem.initial_history = RandomMatrix(rng, n, k + 1, -0.3, 0.3);
  const Matrix other = RandomMatrix(rng, n, k + 1, -0.3, 0.3);
  const Matrix u0 = RandomMatrix(rng, m, horizon, -0.5, 0.5);
  SolverOptions options;
  const Result first = Fresh(problem, options, problem.initial_history, u0);
  const Result second = Fresh(problem, options, other, u0);
  Solver solver(problem, options);
  const SolveSummary b = solver.Solve(other, u0);
  CheckSameBits(Take(solver, b), second);
  const SolveSummary a = solver.Solve(u0);
  CheckSameBits(Take(solver, a), first);
}

TEST_CASE("Solve rejects a history of the wrong shape", "[solver][reentrant]") {
  const Problem problem = MakeCstrProblem(3);
  Solver solver(problem, SolverOptions());
  const Matrix u0 = Matrix::Zero(2, problem.horizon);
  CHECK_THROWS_AS(solver.Solve(Matrix::Zero(4, 3), u0), std::invalid_argument);
  CHECK_THROWS_AS(solver.Solve(Matrix::Zero(3, 4), u0), std::invalid_argument);
}

TEST_CASE("the iteration callback can stop the solve", "[solver][callback]") {
  const Problem problem = MakeCstrProblem(10);
  const Matrix u0 = Matrix::Zero(2, problem.horizon);
  SolverOptions options;
  Solver reference(problem, options);
  const SolveSummary full = reference.Solve(u0);
  REQUIRE(full.iterations > 5);  // so that stopping at 3 is a real stop

  SECTION("after iteration 3: the iterates so far are those of the full solve") {
    Solver solver(problem, options);
    int seen = 0;
    const SolveSummary s = solver.Solve(u0, [&](const IterationRecord& r) {
      ++seen;
      return r.iteration == 3 ? IterationDecision::kStop : IterationDecision::kContinue;
    });
    CHECK(seen == 4);  // records 0..3
    CHECK(s.status == SolverStatus::kStopped);
    CHECK(s.reason == TerminationReason::kCallbackStop);
    CHECK(std::string(ToString(s.reason)) == "stopped_by_callback");
    CHECK(std::string(ToString(s.status)) == "stopped");
    CHECK(s.iterations == 3);
    REQUIRE(s.history.size() == 4);
    for (int r = 0; r <= 3; ++r) CHECK(SameBits(s.history[r].cost, full.history[r].cost));
    CHECK(SameBits(s.final_cost, full.history[3].cost));
    CHECK(solver.policy_matches_trajectory());  // the policy is recomputed at the returned iterate
  }
  SECTION("at the initial rollout: no iteration runs") {
    Solver solver(problem, options);
    const SolveSummary s =
        solver.Solve(u0, [](const IterationRecord&) { return IterationDecision::kStop; });
    CHECK(s.status == SolverStatus::kStopped);
    CHECK(s.iterations == 0);
    CHECK(s.history.size() == 1);
    CHECK(SameBits(s.final_cost, full.initial_cost));
    CHECK(solver.policy_matches_trajectory());
  }
  SECTION("a stop request in the last iteration does not hide convergence") {
    Solver solver(problem, options);
    const SolveSummary s = solver.Solve(u0, [&](const IterationRecord& r) {
      return r.iteration == full.iterations ? IterationDecision::kStop
                                            : IterationDecision::kContinue;
    });
    CHECK(s.status == full.status);
    CHECK(s.reason == full.reason);
  }
  SECTION("a callable with a bool conversion of its own is still called") {
    // Only a function pointer or a std::function can be empty; another callable's operator
    // bool says something else and must not make it "no callback" (it was dropped unseen).
    struct CountingCallback {
      int* seen;
      void operator()(const IterationRecord&) const { ++*seen; }
      explicit operator bool() const { return *seen > 0; }
    };
    Solver solver(problem, options);
    int seen = 0;
    solver.Solve(u0, CountingCallback{&seen});
    CHECK(seen == static_cast<int>(full.history.size()));
  }
  SECTION("a void callback and an empty std::function still compile and never stop") {
    Solver solver(problem, options);
    int seen = 0;
    const SolveSummary s = solver.Solve(u0, [&](const IterationRecord&) { ++seen; });
    CHECK(seen == static_cast<int>(full.history.size()));
    CHECK(s.status == full.status);
    const std::function<void(const IterationRecord&)> empty;
    const SolveSummary e = solver.Solve(u0, empty);
    CHECK(SameBits(e.final_cost, full.final_cost));
  }
}

}  // namespace
}  // namespace test
}  // namespace ddpd
