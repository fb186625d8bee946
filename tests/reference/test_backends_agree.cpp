// SPDX-License-Identifier: BSD-3-Clause
// The structured delayed backward pass against the dense augmented-state reference: classic DDP
// on w = (x_i, ..., x_{i-k}) with the shift dynamics is the same recursion (docs/algorithm.md), so
// both backends must produce the same policies, predictions and iterates up to rounding.
// The last tests check the Solver's contract about which policy it returns.
//
// Tolerances: the CSTR is open-loop unstable (Arrhenius feedback), so rounding differences
// between the two summation orders grow along the horizon and over iterations (measured: gains
// <= 2e-13; costs <= 2e-11 in the first five iterations of the cases below, 1e-10 in a variant
// not run here (k = 2, control regularisation), 1e-6 after 30 iterations). 1e-9 over five
// iterations sits above that and far below any real discrepancy (a missing term moves the first
// iterate at the 1e-3 level or more).

#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <csignal>

#include "ddpd/expr/expression_cost.hpp"
#include "ddpd/models/delayed_rnn.hpp"
#include "ddpd/solver/backward_pass.hpp"
#include "ddpd/solver/solver.hpp"
#include "test_helpers.hpp"

namespace ddpd {
namespace test {
namespace {

constexpr double kBackendTolerance = 1e-9;  // see the header comment

struct Recorded {
  std::vector<IterationRecord> records;
  SolveSummary summary;
};

Recorded SolveWith(const Problem& problem, SolverOptions options, Backend backend) {
  options.backend = backend;
  Solver solver(problem, options);
  Recorded run;
  run.summary = solver.Solve(Matrix::Zero(problem.control_dim(), problem.horizon),
                             [&](const IterationRecord& r) { run.records.push_back(r); });
  return run;
}

// Costs of the first `count` iterations (after the initial rollout) agree between backends, and
// so do the decisions taken (step length, backward-pass restarts, mu).
void CheckSameIterates(const Problem& problem, SolverOptions options, int count) {
  // Only the first `count` iterations are compared: the solves stop there (running the dense
  // reference to convergence took 35-40 s per case under the sanitizers).
  options.max_iterations = std::min(options.max_iterations, count);
  const Recorded structured = SolveWith(problem, options, Backend::kStructured);
  const Recorded dense = SolveWith(problem, options, Backend::kDense);
  INFO("structured: " << structured.summary.Message() << ", J = " << structured.summary.final_cost);
  INFO("dense:      " << dense.summary.Message() << ", J = " << dense.summary.final_cost);
  // Either both reach iteration `count`, or both stop at the same iteration before it.
  const size_t compare = std::min<size_t>(count + 1, structured.records.size());
  CHECK(dense.records.size() >= compare);
  if (compare < static_cast<size_t>(count + 1))
    CHECK(dense.records.size() == structured.records.size());
  REQUIRE(compare >= 2);  // at least one iteration to compare
  for (size_t it = 0; it < std::min(compare, dense.records.size()); ++it) {
    const IterationRecord& s = structured.records[it];
    const IterationRecord& d = dense.records[it];
    INFO("iteration " << it << ": J structured " << s.cost << ", dense " << d.cost);
    CHECK(RelativeDifference(s.cost, d.cost) < kBackendTolerance);
    CHECK(RelativeDifference(s.expected_reduction, d.expected_reduction) < kBackendTolerance);
    CHECK(s.accepted == d.accepted);
    CHECK(s.alpha == d.alpha);  // the same list entry: exact
    CHECK(s.mu == d.mu);        // the same schedule: exact
    CHECK(s.backward_passes == d.backward_passes);
    CHECK(s.line_search_trials == d.line_search_trials);
  }
}

struct PolicyPair {
  Policy structured, dense;
  ExpectedReduction structured_expected, dense_expected;
  bool structured_ok = false, dense_ok = false;
};

PolicyPair RunBothPasses(const Problem& problem, const Trajectory& nominal,
                         const BackwardPassSettings& settings) {
  const std::vector<Matrix> jacobians = JacobiansAlong(problem, nominal);
  PolicyPair p;
  p.structured = p.dense = Policy(problem);
  p.structured_ok = MakeStructuredBackwardPass(problem)->ComputePolicy(
      nominal, jacobians, settings, p.structured, p.structured_expected);
  p.dense_ok = MakeDenseBackwardPass(problem)->ComputePolicy(nominal, jacobians, settings, p.dense,
                                                             p.dense_expected);
  return p;
}

// Feed-forward and gains of every step. Gain blocks j > i multiply states before time 0, whose
// deviations are zero; they are compared too (both backends compute them from the same
// recursion, and a slot mix-up in the structured pass would show there first).
void CheckSamePolicy(const Problem& problem, const Policy& a, const Policy& b) {
  CHECK(RelativeDifference(a.feedforward, b.feedforward) < kBackendTolerance);
  double worst = 0;
  int worst_step = -1;
  for (int i = 0; i < problem.horizon; ++i) {
    const double e = RelativeDifference(a.gains[i], b.gains[i]);
    if (!(e <= worst)) {
      worst = e;
      worst_step = i;
    }
  }
  INFO("largest gain difference " << worst << " at step " << worst_step);
  CHECK(worst < kBackendTolerance);
}

TEST_CASE("paper CSTR: structured and dense backends give the same iterates", "[backends][cstr]") {
  const Method method = GENERATE(Method::kDdp, Method::kIlqr);
  INFO("method " << ToString(method));
  SolverOptions options;  // defaults: state regularisation, backtracking
  options.method = method;
  CheckSameIterates(MakeCstrProblem(10), options, 5);
}

TEST_CASE("CSTR: backends agree with control regularisation", "[backends][cstr]") {
  const Method method = GENERATE(Method::kDdp, Method::kIlqr);
  INFO("method " << ToString(method));
  SolverOptions options;
  options.method = method;
  options.regularization.type = RegularizationType::kControl;
  CheckSameIterates(MakeCstrProblem(10), options, 5);
}

TEST_CASE("CSTR: backends agree at small windows (k = 2, k = 0)", "[backends][cstr]") {
  // k = 2: the shift wraps the slot ring every 3 steps; k = 0: one block, no shift at all.
  const int k = GENERATE(2, 0);
  const CostWindow window = GENERATE(CostWindow::kHistory, CostWindow::kCurrent);
  const Method method = GENERATE(Method::kDdp, Method::kIlqr);
  INFO("k = " << k << ", " << (window == CostWindow::kHistory ? "history" : "current")
              << " window, method " << ToString(method));
  SolverOptions options;
  options.method = method;
  CheckSameIterates(MakeCstrProblem(k, 100, 0.05, window), options, 5);
}

TEST_CASE("CSTR: the first backward pass is the same in both backends", "[backends][cstr]") {
  const int k = GENERATE(10, 2, 0);
  const Method method = GENERATE(Method::kDdp, Method::kIlqr);
  const RegularizationType type =
      GENERATE(RegularizationType::kState, RegularizationType::kControl);
  INFO("k = " << k << ", method " << ToString(method) << ", regularisation " << ToString(type));
  const Problem problem = MakeCstrProblem(k);
  const double mu0 = SolverOptions().regularization.initial;
  // The solver's first backward pass: nominal = open-loop rollout of u = 0, mu = mu_0 = 1; if
  // Q~_uu is not positive definite there, the solver restarts with a larger mu. Both backends
  // must reach the same verdict at mu_0, and agree at the mu the solver accepted.
  const Trajectory nominal = RolloutControls(problem, Matrix::Zero(2, problem.horizon));
  const PolicyPair at_mu0 = RunBothPasses(problem, nominal, {method, type, mu0});
  CHECK(at_mu0.structured_ok == at_mu0.dense_ok);

  SolverOptions options;
  options.method = method;
  options.regularization.type = type;
  options.max_iterations = 1;
  Solver solver(problem, options);
  const SolveSummary summary = solver.Solve(Matrix::Zero(2, problem.horizon));
  REQUIRE(summary.history.size() == 2);
  REQUIRE(summary.history[1].backward_passes >= 1);
  const double mu = summary.history[1].mu;  // of the first successful backward pass
  INFO("first successful mu " << mu << " after " << summary.history[1].backward_passes
                              << " backward passes");
  CHECK(at_mu0.structured_ok == (summary.history[1].backward_passes == 1));

  const PolicyPair p = RunBothPasses(problem, nominal, {method, type, mu});
  REQUIRE(p.structured_ok);
  REQUIRE(p.dense_ok);
  CheckSamePolicy(problem, p.structured, p.dense);
  CHECK(RelativeDifference(p.structured_expected.linear, p.dense_expected.linear) <
        kBackendTolerance);
  CHECK(RelativeDifference(p.structured_expected.quadratic, p.dense_expected.quadratic) <
        kBackendTolerance);
}

// n > 8 takes Eigen's blocked products for V'_{:,0} jac and the Gram matrix, and m = 5
// (2m = 10) the run-time-r small product, instead of the short-dimension kernels the CSTR uses.
TEST_CASE("long inner dimensions: backends agree on a linear model (n = 12, m = 5)",
          "[backends][linear]") {
  std::mt19937 rng(91);
  const std::vector<int> zero_lags = GENERATE(std::vector<int>{}, std::vector<int>{1});
  INFO("zero lags " << zero_lags.size());
  const LinearQuadraticData d =
      MakeLinearQuadratic(rng, 12, 5, 2, 20, CostWindow::kHistory, zero_lags);
  SolverOptions options;  // state regularisation from mu_0 = 1: the rank-2m update runs
  CheckSameIterates(d.problem, options, 5);
}

// The structured pass is compiled for the (n, m) of the shipped problems (4/2, 4/1, 3/1, 2/1,
// 2/2) and has a run-time-size fallback for the rest: each kind against the dense reference on
// a linear model with every lag active (so both slab directions and the value update's wrap
// run), full DDP with state regularisation (the rank-2m update).
TEST_CASE("fixed-size and run-time-size structured passes agree with the dense reference",
          "[backends][linear]") {
  const auto sizes =
      GENERATE(std::pair<int, int>{2, 1}, std::pair<int, int>{2, 2}, std::pair<int, int>{3, 1},
               std::pair<int, int>{4, 1}, std::pair<int, int>{4, 2}, std::pair<int, int>{5, 3},
               std::pair<int, int>{3, 2});
  INFO("n = " << sizes.first << ", m = " << sizes.second);
  std::mt19937 rng(17 + 10 * sizes.first + sizes.second);
  const LinearQuadraticData d =
      MakeLinearQuadratic(rng, sizes.first, sizes.second, 3, 20, CostWindow::kHistory, {});
  SolverOptions options;
  CheckSameIterates(d.problem, options, 5);
}

// A delayed tanh network, all k + 1 = 4 blocks active, n = 10 (> 8; the paper's pendulum
// network has n = 32): full DDP with the network's Hessian contraction on the long-n path. Small
// enough that the dense reference stays quick under the sanitizers (n = 16, N = 30 took 137 s
// there).
TEST_CASE("long inner dimensions: backends agree on a delayed RNN (n = 10, k = 3)",
          "[backends][rnn]") {
  std::mt19937 rng(5);
  const RnnWeights w = RandomRnn(rng, 10, 2, 3, 1, 0.4);
  Problem problem;
  problem.dynamics = std::make_shared<DelayedRnnDynamics>(w);
  Vector target = Vector::Zero(10);
  target.head(2) << 0.5, -0.5;
  problem.stage_cost = std::make_shared<QuadraticWindowCost>(
      Matrix::Identity(10, 10), 0.1 * Matrix::Identity(1, 1), target, CostWindow::kCurrent, 3);
  problem.terminal_cost = std::make_shared<QuadraticWindowCost>(
      10 * Matrix::Identity(10, 10), Matrix(0, 0), target, CostWindow::kCurrent, 3);
  problem.horizon = 12;
  problem.initial_history = Matrix::Zero(10, 4);
  const Method method = GENERATE(Method::kDdp, Method::kIlqr);
  INFO("method " << ToString(method));
  SolverOptions options;
  options.method = method;
  CheckSameIterates(problem, options, 5);
}

// A cost that couples window blocks (lag() in an expression cost: cross Hessians L_{x^j x^l}
// and L_{x^j u} for j >= 1) on the linear models above, a fixed-size pass and the run-time one:
// the structured pass's extra coupling step against the dense pass's full matrices, for the
// first backward pass and the first iterates. The cost is not quadratic (cosh, a quartic), so
// full DDP and iLQR differ.
TEST_CASE("a cost on several lags: backends agree", "[backends][linear][lags]") {
  const auto sizes = GENERATE(std::pair<int, int>{2, 1}, std::pair<int, int>{5, 3});
  const Method method = GENERATE(Method::kDdp, Method::kIlqr);
  INFO("n = " << sizes.first << ", m = " << sizes.second << ", method " << ToString(method));
  const int n = sizes.first, m = sizes.second, k = 3;
  std::mt19937 rng(29 + n);
  LinearQuadraticData d = MakeLinearQuadratic(rng, n, m, k, 20, CostWindow::kHistory, {});
  expr::CostSpec spec;
  for (int r = 1; r <= n; ++r) spec.states.push_back("x" + std::to_string(r));
  for (int c = 1; c <= m; ++c) spec.controls.push_back("u" + std::to_string(c));
  spec.num_delays = k;
  std::string stage = "0.1*u1^2*(1 + lag(x1, 2)^2) + 0.3*u1*lag(x1, 3)";
  std::string terminal = "0";
  for (int r = 1; r <= n; ++r) {
    const std::string x = "x" + std::to_string(r);
    stage += " + 2*(" + x + " - lag(" + x + ", 1))^2 + 0.5*" + x + "^2 + 0.05*(" + x + " - lag(" +
             x + ", 2))^4";
    terminal += " + cosh(" + x + " - lag(" + x + ", 3)) + " + x + "^2";
  }
  for (int c = 1; c <= m; ++c) stage += " + 0.2*u" + std::to_string(c) + "^2";
  spec.expression = stage;
  d.problem.stage_cost = expr::CompileCost(spec);
  spec.terminal = true;
  spec.expression = terminal;
  d.problem.terminal_cost = expr::CompileCost(spec);
  REQUIRE(d.problem.stage_cost->coupling().control_blocks == std::vector<int>{2, 3});
  REQUIRE(d.problem.terminal_cost->coupling().state_pairs ==
          std::vector<std::pair<int, int>>{{0, 3}});

  const Trajectory nominal = RolloutControls(d.problem, Matrix::Zero(m, d.problem.horizon));
  const PolicyPair p = RunBothPasses(d.problem, nominal, {method, RegularizationType::kState, 1.0});
  REQUIRE(p.structured_ok);
  REQUIRE(p.dense_ok);
  CheckSamePolicy(d.problem, p.structured, p.dense);
  CHECK(RelativeDifference(p.structured_expected.linear, p.dense_expected.linear) <
        kBackendTolerance);
  CHECK(RelativeDifference(p.structured_expected.quadratic, p.dense_expected.quadratic) <
        kBackendTolerance);
  SolverOptions options;
  options.method = method;
  CheckSameIterates(d.problem, options, 5);
}

TEST_CASE("Solver::policy() after the last iteration belongs to the returned trajectory",
          "[backends][cstr]") {
  // With max_iterations = 1 the policy the solver exposes is NOT the one of its first backward
  // pass: after the accepted step it is recomputed at the new trajectory, at mu = 0 where Q_uu
  // is positive definite there (iLQR), else with mu decreased once (full DDP on the CSTR).
  // Check exactly that, then that both backends agree on it.
  const Method method = GENERATE(Method::kDdp, Method::kIlqr);
  INFO("method " << ToString(method));
  const Problem problem = MakeCstrProblem(10);
  SolverOptions options;
  options.method = method;
  options.max_iterations = 1;

  Policy from_backend[2];
  for (Backend backend : {Backend::kStructured, Backend::kDense}) {
    options.backend = backend;
    Solver solver(problem, options);
    const SolveSummary summary = solver.Solve(Matrix::Zero(2, problem.horizon));
    REQUIRE(summary.history.size() == 2);
    // An accepted first step: Tassa's schedule then leaves mu = (accepted mu) / factor, however
    // many restarts preceded (p restarts grow the factor to f^p; one success sets it to 1/f).
    REQUIRE(summary.history[1].accepted);
    REQUIRE(solver.policy_matches_trajectory());
    const double decreased = summary.history[1].mu / options.regularization.factor;
    REQUIRE(decreased >= options.regularization.min);  // else the schedule would set mu = 0
    // The mu of the written policy: 0, or the decreased one (the same up to its last bit).
    const double mu_after = summary.policy_regularization == 0 ? 0.0 : decreased;
    if (mu_after != 0) CHECK(summary.policy_regularization == Approx(decreased).epsilon(1e-15));
    if (method == Method::kIlqr) CHECK(summary.policy_regularization == 0);

    const Trajectory& returned = solver.trajectory();
    // The returned trajectory is the accepted closed-loop rollout: consistent states and cost.
    const Trajectory replay = RolloutControls(problem, returned.controls);
    CHECK(replay.states == returned.states);  // the same rollout arithmetic: bit-identical
    CHECK(replay.cost == returned.cost);

    auto pass = backend == Backend::kStructured ? MakeStructuredBackwardPass(problem)
                                                : MakeDenseBackwardPass(problem);
    Policy recomputed(problem);
    ExpectedReduction expected;
    REQUIRE(pass->ComputePolicy(returned, JacobiansAlong(problem, returned),
                                {method, RegularizationType::kState, mu_after}, recomputed,
                                expected));
    // The same pass on the same inputs; only mu may differ in its last bit (the solver
    // multiplies by 1/factor, we divide), which moves the policy by ~1e-16 relative.
    CHECK(RelativeDifference(recomputed.feedforward, solver.policy().feedforward) < 1e-12);
    double worst = 0;
    for (int i = 0; i < problem.horizon; ++i)
      worst = std::max(worst, RelativeDifference(recomputed.gains[i], solver.policy().gains[i]));
    CHECK(worst < 1e-12);  // same reason
    from_backend[backend == Backend::kStructured ? 0 : 1] = solver.policy();

    // And it is not the first pass's policy (which belongs to u = 0): guards the comparison
    // above against comparing a stale policy with itself.
    const Trajectory initial = RolloutControls(problem, Matrix::Zero(2, problem.horizon));
    Policy first(problem);
    REQUIRE(pass->ComputePolicy(initial, JacobiansAlong(problem, initial),
                                {method, RegularizationType::kState, summary.history[1].mu}, first,
                                expected));
    CHECK(RelativeDifference(first.feedforward, solver.policy().feedforward) > 1e-3);
  }
  CheckSamePolicy(problem, from_backend[0], from_backend[1]);
}

// ---------------------------------------------------------------------------------------------
// Solver contract around the policy and construction (solver.hpp). Not backend-specific; kept
// next to the policy test above.

TEST_CASE("Solver::policy() is the previous iterate's when the final backward pass fails",
          "[solver][policy]") {
  // solver.hpp: policy_matches_trajectory() is "false only if the final backward pass failed at
  // every mu up to the limit; the policy then belongs to the previous iterate".
  // Measured case: k = 0, DDP, control regularisation stalls after 5 iterations (mu > max in
  // iteration 5) and the final recomputation fails too.
  const Problem problem = MakeCstrProblem(0);
  SolverOptions options;
  options.backend = Backend::kStructured;
  options.regularization.type = RegularizationType::kControl;
  Solver solver(problem, options);
  const SolveSummary summary = solver.Solve(Matrix::Zero(2, problem.horizon));
  INFO(summary.Message());
  REQUIRE(summary.status == SolverStatus::kStalled);
  REQUIRE_FALSE(solver.policy_matches_trajectory());  // the case the contract is about

  // The last iteration whose backward pass succeeded (and whose step was accepted) produced
  // the returned trajectory from the previous iterate; its policy is the one promised.
  int last = static_cast<int>(summary.history.size()) - 1;
  while (last > 0 && !summary.history[last].accepted) --last;
  REQUIRE(last >= 1);
  SolverOptions before = options;
  before.max_iterations = last - 1;
  Trajectory previous(problem);
  if (last == 1) {
    previous = RolloutControls(problem, Matrix::Zero(2, problem.horizon));
  } else {
    Solver replay(problem, before);
    replay.Solve(Matrix::Zero(2, problem.horizon));  // deterministic: the same iterates
    previous = replay.trajectory();
  }
  Policy expected_policy(problem);
  ExpectedReduction expected;
  REQUIRE(MakeStructuredBackwardPass(problem)->ComputePolicy(
      previous, JacobiansAlong(problem, previous),
      {options.method, options.regularization.type, summary.history[last].mu}, expected_policy,
      expected));
  // The same pass on the same inputs: equal up to rounding of nothing (1e-12 is generous).
  int mismatched = 0, first = -1;
  for (int i = 0; i < problem.horizon; ++i) {
    const bool same =
        RelativeDifference(solver.policy().feedforward.col(i), expected_policy.feedforward.col(i)) <
            1e-12 &&
        RelativeDifference(solver.policy().gains[i], expected_policy.gains[i]) < 1e-12;
    if (!same) {
      ++mismatched;
      if (first < 0) first = i;
    }
  }
  // Guards a fixed bug: the failed backward passes (iteration 5 and the final recomputation)
  // used to write d_i, K_i into policy_ for i = N-1 down to the step where Cholesky failed, so
  // steps 34..99 held values of an aborted pass at mu ~ 1e10 (d ~ 0). They now write into
  // trial_policy_, which replaces policy_ only when complete.
  INFO(mismatched << " of " << problem.horizon << " steps differ, the first at step " << first);
  CHECK(mismatched == 0);
}

TEST_CASE("Solver rejects a problem without dynamics with std::invalid_argument",
          "[solver][validation]") {
  // solver.hpp: "Throws std::invalid_argument if the problem or the options are invalid", and
  // Problem::Validate() names a missing model. Run in a child process, so that a crash fails
  // this test instead of ending the test executable.
  Problem problem = MakeCstrProblem(2);
  problem.dynamics = nullptr;
  REQUIRE_FALSE(problem.Validate().empty());  // the problem itself knows it is invalid
  const pid_t child = fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    for (int sig : {SIGSEGV, SIGBUS, SIGABRT, SIGFPE, SIGILL})
      std::signal(sig, SIG_DFL);  // not Catch's
    int code = 3;                 // constructed: no exception at all
    try {
      Solver solver(problem, SolverOptions());
    } catch (const std::invalid_argument&) {
      code = 0;
    } catch (...) {
      code = 4;
    }
    _exit(code);
  }
  int status = 0;
  REQUIRE(waitpid(child, &status, 0) == child);
  const bool exited = WIFEXITED(status);
  const int code = exited ? WEXITSTATUS(status) : -1;
  const int signal_number = WIFSIGNALED(status) ? WTERMSIG(status) : 0;
  INFO("child exit code " << code
                          << " (0 threw invalid_argument, 3 constructed, 4 threw "
                             "something else), signal "
                          << signal_number);
  // Guards a fixed bug (it used to die with SIGSEGV): Solver's constructor initialised
  // rollout_ws_(problem), which calls problem.dynamics->CreateScratch(), before Validate().
  CHECK(signal_number == 0);
  CHECK(code == 0);
}

}  // namespace
}  // namespace test
}  // namespace ddpd
