// SPDX-License-Identifier: BSD-3-Clause
// Receding-horizon control (sim/receding_horizon.hpp) and the network observer
// (sim/network_observer.hpp) on problems built in code.

#include <catch2/catch.hpp>
#include <random>

#include "ddpd/models/delayed_rnn.hpp"
#include "ddpd/sim/network_observer.hpp"
#include "ddpd/sim/receding_horizon.hpp"
#include "ddpd/solver/rollout.hpp"
#include "ddpd/solver/solver.hpp"
#include "test_helpers.hpp"

namespace ddpd {
namespace test {
namespace {

SolverOptions Tight() {
  SolverOptions o;
  o.max_iterations = 100;
  // Converged to rounding, so that the comparisons below measure the receding-horizon loop, not
  // the first solve's tolerance (what is left of that is bounded in the test).
  o.cost_tolerance = 1e-15;
  o.step_tolerance = 1e-13;
  return o;
}

RecedingHorizonOptions Shrinking(int steps) {
  RecedingHorizonOptions o;
  o.steps = o.horizon = steps;
  o.shrinking = true;
  o.max_iterations = 3;
  o.samples = 1;
  o.threads = 1;
  return o;
}

TEST_CASE("mpc: zero noise, no mismatch, full shrinking horizon reproduces the open-loop optimum",
          "[mpc]") {
  const int N = 40;
  const Problem model = MakeCstrProblem(10, N);
  Solver solver(model, Tight());
  const Matrix u0 = Matrix::Zero(2, N);
  const SolveSummary open_loop = solver.Solve(u0);
  REQUIRE(open_loop.status == SolverStatus::kConverged);
  // The open loop stops once its full step predicts a change below 1e-15 J. The step it then
  // declines (its last feed-forward norm times 1 + |u|: 8.7e-9 here, after steps of 7e-5 and
  // 1e-2, i.e. quadratic convergence) changes J by ~1e-17, below what comparing costs of ~2.4
  // can resolve, so no descent method takes it. The loop's first re-solve (horizon N-1, smaller
  // J) does, so the loop's controls may differ from the open loop's by up to that step (measured
  // 4.5e-9) and its states by what that moves them (measured 4.7e-10: dt = 0.05 scales them);
  // a wrong window or history in the loop shows at the 1e-2 level. The 1e-9 adds rounding over
  // 40 re-solves (~1e-13 each).
  const double declined =
      open_loop.history.back().step_norm * (1 + solver.trajectory().controls.cwiseAbs().maxCoeff());
  REQUIRE(declined < 3e-8);  // 3x the measured value: else the open loop stopped early
  const double tol = 1e-9 + 2 * declined;
  Problem plant = model;  // the same model: no mismatch
  for (int every : {1, 3}) {
    INFO("resolve_every " << every);
    RecedingHorizonOptions o = Shrinking(N);
    o.resolve_every = every;
    const RecedingHorizonResult r = RunRecedingHorizon(model, Tight(), u0, plant, o);
    const SampleOutcome& run = r.samples[0].run;
    REQUIRE_FALSE(run.diverged);
    // Bellman: the tail of the optimum is optimal for every re-solve, which starts on it and
    // stops at once (after the first has taken the declined step above).
    const Trajectory& opt = solver.trajectory();
    CHECK((run.controls - opt.controls).cwiseAbs().maxCoeff() < tol);
    CHECK((run.states - opt.states.rightCols(N + 1)).cwiseAbs().maxCoeff() < tol);
    CHECK(std::abs(run.cost - open_loop.final_cost) < 1e-9 * open_loop.final_cost);
    CHECK(r.samples[0].resolves.size() == static_cast<size_t>((N + every - 1) / every));
    CHECK(r.samples[0].resolves[1].horizon == N - every);  // shrinking: ends at `steps`
    // The first plan is the open-loop optimum (the final-state error's reference).
    CHECK((r.first_plan_states - opt.states.rightCols(N + 1)).cwiseAbs().maxCoeff() == 0.0);
  }
}

TEST_CASE("mpc: the warm start is the previous plan shifted, with its gains on the new window",
          "[mpc]") {
  Matrix previous(2, 4);
  previous << 1, 2, 3, 4, 5, 6, 7, 8;
  Matrix warm(2, 4);
  ShiftWarmStart(previous, 2, warm);
  Matrix expected(2, 4);
  expected << 3, 4, 4, 4, 7, 8, 8, 8;  // shifted by the elapsed steps, the last control repeated
  CHECK(warm == expected);
  ShiftWarmStart(previous, 0, warm);
  CHECK(warm == previous);
  Matrix in_place = previous;
  ShiftWarmStart(in_place, 1, in_place);  // the fallback shifts its own warm start
  expected << 2, 3, 4, 4, 6, 7, 8, 8;
  CHECK(in_place == expected);

  // The closed-loop shift on the CSTR (k = 2): solve, then warm-start a re-solve 3 steps later.
  const int N = 12, e = 3;
  const Problem model = MakeCstrProblem(2, N);
  Solver solver(model, Tight());
  solver.Solve(Matrix::Zero(2, N));
  const Trajectory& plan = solver.trajectory();
  Problem shorter = model;
  shorter.horizon = N - e;
  Trajectory warm_traj(shorter);
  Vector deviation(4), control(2);
  // On the plan: the window is the plan's own (x_3, x_2, x_1): every deviation is zero, so the
  // controls are exactly the shifted plan.
  Matrix window(4, 3);
  for (int j = 0; j < 3; ++j) window.col(j) = plan.state(e - j);
  warm_traj.SetHistory(window);
  REQUIRE(
      ClosedLoopWarmStart(model, plan, solver.policy(), e, warm_traj, deviation, control, nullptr));
  CHECK(warm_traj.controls == plan.controls.rightCols(N - e));
  // Off the plan: the first control adds K_j(e) (x_{-j} - xbar_{e-j}) for j = 0..2, by hand.
  Matrix disturbed = window;
  disturbed(0, 0) += 0.02;
  disturbed(2, 1) -= 0.01;
  disturbed(3, 2) += 0.005;
  warm_traj.SetHistory(disturbed);
  REQUIRE(
      ClosedLoopWarmStart(model, plan, solver.policy(), e, warm_traj, deviation, control, nullptr));
  Vector u = plan.controls.col(e);
  for (int j = 0; j < 3; ++j)
    u += solver.policy().gains[e].middleCols(4 * j, 4) * (disturbed.col(j) - window.col(j));
  // The same sums in another order: a few ulps.
  CHECK((warm_traj.controls.col(0) - u).cwiseAbs().maxCoeff() < 1e-14);
  // Its states are the model's rollout of its controls from the new window.
  Trajectory check = warm_traj;
  RolloutWorkspace ws(shorter);
  REQUIRE(RolloutOpenLoop(shorter, check, ws));
  CHECK(check.states == warm_traj.states);
}

TEST_CASE("mpc: results do not depend on the thread count", "[mpc]") {
  const int N = 20;
  const Problem model = MakeCstrProblem(4, N);
  RecedingHorizonOptions o;
  o.steps = 25;  // beyond the model's horizon: a fixed 20-step prediction
  o.horizon = 10;
  o.max_iterations = 2;
  o.samples = 6;
  o.noise_sigma = 0.05;
  o.seed = 7;
  Problem plant = model;
  plant.horizon = o.steps;
  std::vector<RecedingHorizonResult> runs;
  for (int threads : {1, 2, 3}) {
    o.threads = threads;
    runs.push_back(RunRecedingHorizon(model, Tight(), Matrix::Zero(2, N), plant, o));
  }
  for (size_t t = 1; t < runs.size(); ++t)
    for (int s = 0; s < o.samples; ++s) {
      const MpcSampleOutcome &a = runs[0].samples[s], &b = runs[t].samples[s];
      CHECK(a.run.states == b.run.states);  // bit for bit
      CHECK(a.run.controls == b.run.controls);
      CHECK(a.run.cost == b.run.cost);
      REQUIRE(a.resolves.size() == b.resolves.size());
      for (size_t i = 0; i < a.resolves.size(); ++i) {
        CHECK(a.resolves[i].iterations == b.resolves[i].iterations);
        CHECK(a.resolves[i].predicted_cost == b.resolves[i].predicted_cost);
      }
    }
  // The samples differ from each other (their own noise streams): the check above can fail.
  CHECK(runs[0].samples[0].run.states != runs[0].samples[1].run.states);
}

TEST_CASE("network observer: on a plant that is the network itself it tracks every hidden unit",
          "[mpc]") {
  std::mt19937 rng(3);
  const int n = 8, visible = 2, k = 2, m = 1, steps = 30;
  const auto network = std::make_shared<DelayedRnnDynamics>(RandomRnn(rng, n, visible, k, m));
  const auto observation = std::make_shared<HeadObservation>(n, visible);
  const Matrix history = RandomMatrix(rng, n, k + 1, -0.5, 0.5);
  NetworkObserver observer(network, observation, history, steps);
  // The plant: the network from the same window; its hidden units are never shown to the observer.
  Problem plant;
  plant.dynamics = network;
  plant.horizon = steps;
  plant.initial_history = history;
  Trajectory traj(plant);
  observer.Reset(traj.state(0));
  for (int i = 0; i < steps; ++i) {
    const Vector u = RandomVector(rng, m);
    traj.controls.col(i) = u;
    network->Next(traj.window(i), u, traj.state(i + 1), nullptr);
    observer.Advance(u, traj.state(i + 1));
  }
  for (int t = -k; t <= steps; ++t)
    CHECK(observer.state(t) == traj.state(t));  // the same arithmetic
  // A wrong measurement moves the visible states at once and the hidden ones only through the
  // network: the hidden units follow the measured history.
  observer.Reset(traj.state(0));
  Vector off = traj.state(1);
  off.head(visible).array() += 0.1;
  observer.Advance(traj.controls.col(0), off);
  CHECK(observer.state(1).head(visible) == off.head(visible));
  CHECK(observer.state(1).tail(n - visible) == traj.state(1).tail(n - visible));
  observer.Advance(traj.controls.col(1), traj.state(2));
  CHECK(observer.state(2).tail(n - visible) != traj.state(2).tail(n - visible));
  Matrix window(n, k + 1);
  observer.Window(2, window);
  CHECK(window.col(1) == observer.state(1));
}

NetworkObserverSettings Kalman(double process, double measurement, double initial) {
  NetworkObserverSettings s;
  s.correction = ObserverCorrection::kKalman;
  s.noise.hidden_process = s.noise.visible_process = process;
  s.noise.measurement = measurement;
  s.noise.initial = initial;
  return s;
}

TEST_CASE("kalman observer: without process noise and initial variance it only predicts", "[mpc]") {
  std::mt19937 rng(5);
  const int n = 8, visible = 2, k = 2, m = 1, steps = 20;
  const auto network = std::make_shared<DelayedRnnDynamics>(RandomRnn(rng, n, visible, k, m));
  const auto plant_network = std::make_shared<DelayedRnnDynamics>(RandomRnn(rng, n, visible, k, m));
  const auto observation = std::make_shared<HeadObservation>(n, visible);
  const Matrix history = RandomMatrix(rng, n, k + 1, -0.5, 0.5);
  // P_0 = 0 and Q = 0 keep P = 0, so the gain is exactly 0: the measurements of another
  // network (which disagree with the prediction) must not move the estimate by a single bit.
  NetworkObserver observer(network, observation, history, steps, Kalman(0, 1e-6, 0));
  Problem own;
  own.dynamics = network;
  own.horizon = steps;
  own.initial_history = history;
  Trajectory predicted(own), plant_traj(own);
  plant_traj.SetHistory(history);
  observer.Reset(plant_traj.state(0));
  for (int i = 0; i < steps; ++i) {
    const Vector u = RandomVector(rng, m);
    network->Next(predicted.window(i), u, predicted.state(i + 1), nullptr);
    plant_network->Next(plant_traj.window(i), u, plant_traj.state(i + 1), nullptr);
    observer.Advance(u, plant_traj.state(i + 1));
  }
  REQUIRE(plant_traj.state(steps).head(visible) != predicted.state(steps).head(visible));
  for (int t = -k; t <= steps; ++t) CHECK(observer.state(t) == predicted.state(t));
}

TEST_CASE("kalman observer: it recovers hidden units that replacing the visible ones leaves wrong",
          "[mpc]") {
  std::mt19937 rng(7);
  const int n = 8, visible = 2, k = 2, m = 1, steps = 60;
  const auto network = std::make_shared<DelayedRnnDynamics>(RandomRnn(rng, n, visible, k, m));
  const auto observation = std::make_shared<HeadObservation>(n, visible);
  // The plant is the network itself from a window whose hidden units the observer does not know
  // (it starts from zeros there); both observers see the same visible states.
  const Matrix truth = RandomMatrix(rng, n, k + 1, -0.8, 0.8);
  Matrix guess = truth;
  guess.bottomRows(n - visible).setZero();
  Problem plant;
  plant.dynamics = network;
  plant.horizon = steps;
  plant.initial_history = truth;
  Trajectory traj(plant);
  traj.SetHistory(truth);
  // The model is exact here: tiny process and measurement noise, an initial variance that covers
  // the unknown hidden units (|h| <= 0.8).
  NetworkObserver replace(network, observation, guess, steps);
  NetworkObserver kalman(network, observation, guess, steps, Kalman(1e-10, 1e-10, 0.25));
  replace.Reset(traj.state(0));
  kalman.Reset(traj.state(0));
  for (int i = 0; i < steps; ++i) {
    const Vector u = 0.5 * RandomVector(rng, m);
    network->Next(traj.window(i), u, traj.state(i + 1), nullptr);
    replace.Advance(u, traj.state(i + 1));
    kalman.Advance(u, traj.state(i + 1));
  }
  const double replace_error = (replace.state(steps) - traj.state(steps)).tail(n - visible).norm();
  const double kalman_error = (kalman.state(steps) - traj.state(steps)).tail(n - visible).norm();
  const double initial_error = truth.col(0).tail(n - visible).norm();
  INFO("hidden-unit error: initial " << initial_error << ", replace " << replace_error
                                     << ", kalman " << kalman_error);
  // Measured: replace keeps ~0.05-0.1 of the initial error here (the network forgets slowly),
  // the filter drives it to ~1e-6; 1e-3 of the initial error leaves a wide margin on both sides.
  CHECK(kalman_error < 1e-3 * initial_error);
  CHECK(replace_error > 1e-3 * initial_error);  // the check above measures the filter, not luck
}

TEST_CASE("kalman observer: a precise measurement fixes the visible units", "[mpc]") {
  std::mt19937 rng(9);
  const int n = 6, visible = 2, k = 1, m = 1, steps = 10;
  const auto network = std::make_shared<DelayedRnnDynamics>(RandomRnn(rng, n, visible, k, m));
  const auto observation = std::make_shared<HeadObservation>(n, visible);
  const Matrix history = RandomMatrix(rng, n, k + 1, -0.5, 0.5);
  // r = 1e-14 against P⁻ >= q_v = 1e-2: the visible estimate keeps r / (P⁻ + r) <= 1e-12 of the
  // innovation (|innovation| <= 2 here: tanh units against measurements in [-1, 1]).
  NetworkObserver observer(network, observation, history, steps, Kalman(1e-2, 1e-14, 1e-2));
  observer.Reset(Vector::Zero(n));
  for (int i = 0; i < steps; ++i) {
    const Vector y = RandomVector(rng, n);
    observer.Advance(RandomVector(rng, m), y);
    CHECK((observer.state(i + 1).head(visible) - y.head(visible)).cwiseAbs().maxCoeff() < 1e-11);
  }
}

}  // namespace
}  // namespace test
}  // namespace ddpd
