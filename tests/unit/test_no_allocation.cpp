// SPDX-License-Identifier: BSD-3-Clause
// The structured solver allocates nothing on the heap inside an iteration.
//
// This executable counts heap allocations (tests/malloc_counter.hpp: the C allocation functions
// are interposed, or under AddressSanitizer its allocation hook counts). The iteration callback
// records the counter into preallocated storage (it allocates nothing itself); between the callback
// of the initial rollout and the last one the counter must not move, nor between the last callback
// and the return (the final policy recomputation). (Iteration 1 used to be excluded: Solve built
// the fixed line search's one-entry std::vector there; it is now a Solver member.) Everything
// inside the loop, including iterations whose backward pass restarts with a larger mu, whose line
// search fails, or where the solve stalls, is covered; the last test covers a whole repeated
// Solve.
// The dense backend is a reference and may allocate; it is not tested here.

#include <errno.h>

#include <array>
#include <atomic>
#include <catch2/catch.hpp>
#include <cstddef>
#include <cstdlib>

#include "constraint_builders.hpp"
#include "ddpd/models/delayed_rnn.hpp"
#include "ddpd/sim/network_observer.hpp"
#include "ddpd/sim/receding_horizon.hpp"
#include "ddpd/solver/solver.hpp"
#include "malloc_counter.hpp"
#include "test_helpers.hpp"

namespace ddpd {
namespace test {
namespace {

// What the callback saw, in storage sized before the solve.
struct Trace {
  static constexpr int kCapacity = 1024;
  std::array<long, kCapacity> allocations{};  // counter at each callback
  std::array<IterationRecord, kCapacity> records{};
  int size = 0;
};

struct Outcome {
  Trace trace;
  SolveSummary summary;
  long before_solve = 0, after_solve = 0;
};

Outcome SolveTraced(const Problem& problem, const SolverOptions& options, const Matrix& initial) {
  REQUIRE(options.backend == Backend::kStructured);
  REQUIRE(options.max_iterations < Trace::kCapacity);
  Outcome out;
  Solver solver(problem, options);
  Trace* trace = &out.trace;
  const Solver::IterationCallback callback = [trace](const IterationRecord& r) {
    if (trace->size < Trace::kCapacity) {
      trace->allocations[trace->size] = g_allocations.load(std::memory_order_relaxed);
      trace->records[trace->size] = r;  // a plain struct of scalars: no allocation
      ++trace->size;
    }
  };
  out.before_solve = g_allocations.load();
  out.summary = solver.Solve(initial, callback);
  out.after_solve = g_allocations.load();
  return out;
}

// Counts of what happened in iterations 1..last (the checked window).
struct Coverage {
  int iterations = 0, restarts = 0, rejected = 0, backtracked = 0, expanded = 0;
};

Coverage CheckNoAllocation(const Outcome& out) {
  const Trace& t = out.trace;
  INFO(out.summary.Message() << ", " << t.size - 1
                             << " iterations, J = " << out.summary.final_cost);
  REQUIRE(t.size == static_cast<int>(out.summary.history.size()));  // one callback per record
  REQUIRE(t.size >= 3);  // at least one iteration inside the checked window
  Coverage c;
  for (int it = 1; it < t.size; ++it) {
    const IterationRecord& r = t.records[it];
    INFO("iteration " << it << ": allocations since the initial rollout: "
                      << t.allocations[it] - t.allocations[0] << " (backward passes "
                      << r.backward_passes << ", trials " << r.line_search_trials << ", accepted "
                      << r.accepted << ")");
    CHECK(t.allocations[it] == t.allocations[0]);  // exactly zero allocations
    ++c.iterations;
    c.restarts += r.backward_passes - 1;
    c.rejected += r.accepted ? 0 : 1;
    // By the step taken: the trial count also grows with the expansion's doubled steps.
    c.backtracked += r.accepted && r.alpha < 1 ? 1 : 0;
    c.expanded += r.accepted && r.alpha > 1 ? 1 : 0;
  }
  // The policy recomputation after the loop (at the returned trajectory) is allocation-free too.
  CHECK(out.after_solve == t.allocations[t.size - 1]);
  return c;
}

SolverOptions Structured(Method method) {
  SolverOptions options;
  options.method = method;
  options.backend = Backend::kStructured;
  return options;
}

TEST_CASE("allocation counter sees allocations", "[allocation]") {
  // Guards the interposition itself: if the counter were not wired in, every other test here
  // would pass vacuously.
  const long before = g_allocations.load();
  Matrix* m = new Matrix(20, 20);  // operator new and Eigen's aligned_malloc
  g_sink = m->data();
  std::vector<double>* v = new std::vector<double>(100);
  g_sink = v->data();
  const long after = g_allocations.load();
  delete v;
  delete m;
  CHECK(after - before == 4);  // two operator new, the matrix data, the vector data
}

TEST_CASE("structured solver: no allocation inside iterations on the paper CSTR (k = 10)",
          "[allocation][cstr]") {
  const Problem problem = MakeCstrProblem(10);
  const Matrix u0 = Matrix::Zero(2, problem.horizon);
  Coverage total;
  auto add = [&](const Coverage& c) {
    total.iterations += c.iterations;
    total.restarts += c.restarts;
    total.rejected += c.rejected;
    total.backtracked += c.backtracked;
    total.expanded += c.expanded;
  };
  SECTION("ddp and ilqr, defaults") {
    for (Method method : {Method::kDdp, Method::kIlqr}) {
      INFO("method " << ToString(method));
      add(CheckNoAllocation(SolveTraced(problem, Structured(method), u0)));
    }
    CHECK(total.expanded > 0);  // the step expansion's rollouts ran inside the checked window
  }
  SECTION("ddp, control regularisation: restarts until mu exceeds its limit (stall)") {
    SolverOptions options = Structured(Method::kDdp);
    options.regularization.type = RegularizationType::kControl;
    const Outcome out = SolveTraced(problem, options, u0);
    CHECK(out.summary.status == SolverStatus::kStalled);
    add(CheckNoAllocation(out));
    CHECK(total.restarts > 0);  // the restart loop ran inside the checked window
  }
  SECTION("ddp and ilqr, demanding line search: rejected steps and growing mu") {
    for (Method method : {Method::kDdp, Method::kIlqr}) {
      INFO("method " << ToString(method));
      SolverOptions options = Structured(method);
      options.line_search.min_reduction_ratio = 0.9;  // most steps of a nonlinear model fail
      options.max_iterations = 40;
      add(CheckNoAllocation(SolveTraced(problem, options, u0)));
    }
    CHECK(total.rejected > 0);     // iterations where every step length failed
    CHECK(total.backtracked > 0);  // iterations accepted after trying alpha < 1
  }
  SECTION("ddp and ilqr with control bounds (box QP, clamped forward pass)") {
    for (int box = 0; box < 2; ++box)
      for (Method method : {Method::kDdp, Method::kIlqr}) {
        INFO("method " << ToString(method) << ", box " << box);
        Problem bounded = problem;
        bounded.control_bounds.lower =
            box == 0 ? Vector::Constant(2, -0.5) : Vector(Eigen::Vector2d(-0.2, -1.0));
        bounded.control_bounds.upper =
            box == 0 ? Vector::Constant(2, 0.5) : Vector(Eigen::Vector2d(1.0, 0.25));
        const Outcome out = SolveTraced(bounded, Structured(method), u0);
        CHECK(out.summary.active_bounds > 0);  // the bounds bind at the solution
        add(CheckNoAllocation(out));
      }
  }
  SECTION("ilqr, the paper's fixed step alpha = 0.4 without regularisation") {
    SolverOptions options = Structured(Method::kIlqr);
    options.line_search.type = LineSearchType::kFixed;
    options.regularization.type = RegularizationType::kNone;
    options.max_iterations = 20;
    add(CheckNoAllocation(SolveTraced(problem, options, u0)));
  }
  INFO("covered: " << total.iterations << " iterations, " << total.restarts << " restarts, "
                   << total.rejected << " rejected, " << total.backtracked << " backtracked");
  CHECK(total.iterations > 0);
}

TEST_CASE("structured solver: no allocation inside iterations on the CSTR with a fractional delay",
          "[allocation][cstr][delay]") {
  // tau = 0.52 s at dt = 0.05: 10.4 steps, read between slots (the interpolated argument and
  // the history cost's partial block are the new work per step).
  const DelayInterpolation interpolation =
      GENERATE(DelayInterpolation::kLinear, DelayInterpolation::kCubic);
  const double steps = 10.4;
  Problem problem = MakeCstrProblem(10);
  const auto dynamics = std::make_shared<EulerDiscretization>(std::make_shared<TwoStageCstr>(),
                                                              0.05, steps, interpolation);
  const int k = dynamics->num_delays();
  problem.dynamics = dynamics;
  problem.stage_cost =
      std::make_shared<QuadraticWindowCost>(Matrix::Identity(4, 4), 0.1 * Matrix::Identity(2, 2),
                                            Vector::Zero(4), CostWindow::kHistory, k, steps);
  problem.terminal_cost = std::make_shared<QuadraticWindowCost>(
      Matrix::Identity(4, 4), Matrix(0, 0), Vector::Zero(4), CostWindow::kHistory, k, steps);
  // A copy first: assigning a replicate of its own column would resize under the read.
  const Vector x0 = problem.initial_history.col(0);
  problem.initial_history = x0.replicate(1, k + 1);
  const Matrix u0 = Matrix::Zero(2, problem.horizon);
  for (Method method : {Method::kDdp, Method::kIlqr}) {
    INFO("method " << ToString(method));
    const Outcome out = SolveTraced(problem, Structured(method), u0);
    CHECK(CheckNoAllocation(out).iterations > 0);
  }
}

TEST_CASE("structured solver: no allocation inside iterations on a linear model",
          "[allocation][linear]") {
  std::mt19937 rng(4242);
  // k = 3 with an inactive middle lag; history window: every slot of the ring is in use.
  const LinearQuadraticData d = MakeLinearQuadratic(rng, 3, 2, 3, 30, CostWindow::kHistory, {1});
  const Matrix u0 = RandomMatrix(rng, d.m, d.horizon);
  for (Method method : {Method::kDdp, Method::kIlqr}) {
    INFO("method " << ToString(method));
    // Default state regularisation: mu_0 = 1 is not exact, so several iterations run while mu
    // decays (with mu = 0 an LQ problem is solved in one iteration and nothing would be checked).
    CheckNoAllocation(SolveTraced(d.problem, Structured(method), u0));
    SolverOptions demanding = Structured(method);
    demanding.line_search.min_reduction_ratio = 0.999999;
    demanding.max_iterations = 30;
    const Coverage c = CheckNoAllocation(SolveTraced(d.problem, demanding, u0));
    CHECK(c.rejected + c.backtracked > 0);
  }
}

}  // namespace
}  // namespace test
}  // namespace ddpd

namespace ddpd {
namespace test {
namespace {

// n = 12 > 8 takes Eigen's blocked products for V'_{:,0} jac and the Gram matrix (the RNN's
// path), and m = 5 (2m = 10) the run-time-r small product: both must stay allocation-free.
TEST_CASE("structured solver: no allocation inside iterations with long inner dimensions",
          "[allocation][linear]") {
  std::mt19937 rng(77);
  const LinearQuadraticData d = MakeLinearQuadratic(rng, 12, 5, 2, 20, CostWindow::kHistory, {});
  const Matrix u0 = RandomMatrix(rng, d.m, d.horizon);
  for (Method method : {Method::kDdp, Method::kIlqr}) {
    INFO("method " << ToString(method));
    const Coverage c = CheckNoAllocation(SolveTraced(d.problem, Structured(method), u0));
    CHECK(c.iterations > 1);
  }
}

}  // namespace
}  // namespace test
}  // namespace ddpd

namespace ddpd {
namespace test {
namespace {

// A Solve on an existing Solver, into a summary that already holds max_iterations + 1 records,
// allocates nothing at all: from its first line to its return, initial rollout, every
// iteration and the final policy recomputation included (the re-entrant use: one workspace
// solved again and again, e.g. from new histories).
TEST_CASE("structured solver: a repeated Solve on one Solver allocates nothing",
          "[allocation][reentrant]") {
  const Problem problem = MakeCstrProblem(10);
  const Matrix u0 = Matrix::Zero(2, problem.horizon);
  Matrix other = problem.initial_history;
  other(0, 0) += 0.01;
  other.rightCols(3) *= 0.9;
  for (Method method : {Method::kDdp, Method::kIlqr}) {
    INFO("method " << ToString(method));
    const SolverOptions options = Structured(method);
    Solver solver(problem, options);
    SolveSummary summary;
    summary.history.reserve(options.max_iterations + 1);
    solver.Solve(problem.initial_history, u0, summary);
    const int first_iterations = summary.iterations;
    long before = g_allocations.load();
    solver.Solve(other, u0, summary);
    long after = g_allocations.load();
    CHECK(summary.status != SolverStatus::kNoFiniteSolution);
    CHECK(summary.iterations > 1);  // iterations ran inside the counted window
    CHECK(after - before == 0);
    before = g_allocations.load();
    solver.Solve(problem.initial_history, u0, summary);
    after = g_allocations.load();
    CHECK(after - before == 0);
    CHECK(summary.iterations == first_iterations);
  }
}

// The augmented-Lagrangian outer loop: the paper CSTR with x4 <= 0.02 (binds, several outer
// iterations) and x2 >= -0.5 (a ">=" constraint, inactive), inside the iterations and over a
// whole repeated Solve. The summary holds a record per inner iteration of every outer one.
TEST_CASE("structured solver: a constrained solve allocates nothing inside its iterations",
          "[allocation][constraints]") {
  Problem problem = MakeCstrProblem(10);
  problem.constraints = {
      ExpressionConstraint(problem, "x4 - 0.02", ConstraintSteps::kStates),
      ExpressionConstraint(problem, "x2 + 0.5", ConstraintSteps::kStates,
                           ConstraintType::kInequality, -1.0),
  };
  const Matrix u0 = Matrix::Zero(2, problem.horizon);
  for (Method method : {Method::kDdp, Method::kIlqr}) {
    INFO("method " << ToString(method));
    const SolverOptions options = Structured(method);
    const Outcome traced = SolveTraced(problem, options, u0);
    CheckNoAllocation(traced);
    CHECK(traced.summary.outer_iterations >= 2);  // multiplier updates inside the window
    Solver solver(problem, options);
    SolveSummary summary;
    summary.history.reserve((options.max_iterations + 1) * (options.constraints.max_outer + 1));
    solver.Solve(problem.initial_history, u0, summary);
    const int first_iterations = summary.iterations;
    const long before = g_allocations.load();
    solver.Solve(problem.initial_history, u0, summary);
    const long after = g_allocations.load();
    CHECK(after - before == 0);
    CHECK(summary.iterations == first_iterations);
    CHECK(summary.outer_iterations >= 2);
  }
}

TEST_CASE("mpc: a re-solve allocates nothing", "[allocation][mpc]") {
  // Everything a run allocates is sized once per worker (solvers, trajectories) or once per
  // sample (its states, controls and re-solve records: 3 allocations); a re-solve or a plant
  // step that allocated would add to the count for each of the extra steps or re-solves.
  const Problem model = MakeCstrProblem(4, 20);
  SolverOptions options;
  options.max_iterations = 30;
  const auto count = [&](int steps, int samples, bool shrinking) {
    RecedingHorizonOptions o;
    o.steps = steps;
    o.horizon = shrinking ? steps : 15;
    o.shrinking = shrinking;
    o.max_iterations = 2;
    o.samples = samples;
    o.threads = 1;  // no thread is started
    o.noise_sigma = 0.05;
    Problem plant = model;
    plant.horizon = steps;
    const Matrix u0 = Matrix::Zero(2, 20);
    const long before = g_allocations.load();
    const RecedingHorizonResult r = RunRecedingHorizon(model, options, u0, plant, o);
    const long allocations = g_allocations.load() - before;
    REQUIRE_FALSE(r.samples.back().run.diverged);
    CHECK(r.samples.back().resolves.back().iterations > 0);  // re-solves iterated in the window
    return allocations;
  };
  // A fixed horizon: 30 more steps (and re-solves), not one more allocation.
  CHECK(count(10, 1, false) == count(40, 1, false));
  // A shrinking horizon sizes one solver per length up front; a second sample of 40 re-solves
  // on the same worker adds only its 3 outputs.
  CHECK(count(40, 2, true) - count(40, 1, true) == 3);
  CHECK(count(40, 2, false) - count(40, 1, false) == 3);
}

TEST_CASE("kalman observer: a step allocates nothing", "[allocation][mpc]") {
  // The pendulum network's size (n = 32, k = 3: a 128-unit window), where Eigen's products are
  // large enough to want blocking buffers.
  std::mt19937 rng(11);
  const int n = 32, visible = 2, k = 3, m = 1, steps = 40;
  const auto network = std::make_shared<DelayedRnnDynamics>(RandomRnn(rng, n, visible, k, m));
  const auto observation = std::make_shared<HeadObservation>(n, visible);
  NetworkObserverSettings settings;
  settings.correction = ObserverCorrection::kKalman;
  NetworkObserver observer(network, observation, RandomMatrix(rng, n, k + 1, -0.5, 0.5), steps,
                           settings);
  const Vector u = Vector::Constant(m, 0.3);
  const Vector y = Vector::Constant(n, 0.1);
  const auto count = [&](int advances) {
    const long before = g_allocations.load();
    observer.Reset(y);
    for (int i = 0; i < advances; ++i) observer.Advance(u, y);
    return g_allocations.load() - before;
  };
  CHECK(count(5) == 0);
  CHECK(count(40) == 0);
}

}  // namespace
}  // namespace test
}  // namespace ddpd
