// SPDX-License-Identifier: BSD-3-Clause
// Time in receding-horizon control (sim/receding_horizon.hpp, sim/time_origin.hpp) and in the
// network observer: a model or cost that reads t is evaluated at the absolute time of each step,
// in every re-solve, in the warm start's rollout and in the observer's prediction.

#include <catch2/catch.hpp>
#include <cmath>

#include "ddpd/expr/expression_cost.hpp"
#include "ddpd/expr/expression_dynamics.hpp"
#include "ddpd/sim/network_observer.hpp"
#include "ddpd/sim/receding_horizon.hpp"
#include "ddpd/sim/time_origin.hpp"
#include "ddpd/solver/solver.hpp"
#include "test_helpers.hpp"

namespace ddpd {
namespace test {
namespace {

// configs/linear_delayed_discrete.yaml with a forcing term 0.5 sin(2t) in its second equation
// (the example of docs/simulation-and-mpc.md), and a stage cost that also reads t: x1 tracks
// 0.2 cos(t).
Problem TimeVaryingLinear(int horizon) {
  expr::ModelSpec spec;
  spec.kind = expr::ModelSpec::Kind::kDiscrete;
  spec.dt = 0.1;
  spec.states = {"x1", "x2"};
  spec.controls = {"u"};
  spec.equations = {{"x1", "x1 + 0.1*x2"},
                    {"x2", "0.95*x2 + 0.05*lag(x1, 1) + 0.1*u + 0.5*sin(2*t)"}};
  expr::CostSpec stage;
  stage.states = spec.states;
  stage.controls = spec.controls;
  stage.num_delays = 1;
  stage.expression = "(x1 - 0.2*cos(t))^2 + 0.1*x2^2 + 0.01*u^2";
  expr::CostSpec terminal = stage;
  terminal.terminal = true;
  terminal.expression = "10*x1^2 + x2^2";
  Problem p;
  p.dynamics = expr::CompileModel(spec);
  p.stage_cost = expr::CompileCost(stage);
  p.terminal_cost = expr::CompileCost(terminal);
  p.horizon = horizon;
  p.time_step = 0.1;
  p.initial_history = Matrix::Zero(2, 2);
  p.initial_history(0, 0) = p.initial_history(0, 1) = 1.0;
  return p;
}

SolverOptions Exact() {
  SolverOptions o;
  o.method = Method::kDdp;
  o.regularization.type = RegularizationType::kNone;
  o.max_iterations = 50;
  o.cost_tolerance = 1e-15;
  o.step_tolerance = 1e-13;
  return o;
}

TEST_CASE("mpc time: noiseless shrinking MPC of a time-varying problem is the open-loop optimum",
          "[mpc][time]") {
  const int N = 50;
  const Problem model = TimeVaryingLinear(N);
  Solver open_loop(model, Exact());
  const Matrix u0 = Matrix::Zero(1, N);
  const SolveSummary summary = open_loop.Solve(u0);
  REQUIRE(summary.status == SolverStatus::kConverged);
  RecedingHorizonOptions o;
  o.steps = o.horizon = N;
  o.shrinking = true;
  o.max_iterations = 3;
  o.samples = 1;
  o.threads = 1;
  for (int every : {1, 4}) {
    INFO("resolve_every " << every);
    o.resolve_every = every;
    const RecedingHorizonResult r = RunRecedingHorizon(model, Exact(), u0, model, o);
    const SampleOutcome& run = r.samples[0].run;
    REQUIRE_FALSE(run.diverged);
    // Linear dynamics and a quadratic cost: every re-solve is an LQ problem that undamped DDP
    // solves in one step, and it starts on the tail of the optimum (Bellman), so only rounding
    // over 50 re-solves is left (measured: no difference at Catch's printed precision); 1e-8
    // leaves room for another build's rounding (FMA). Re-solves that see t restart at 0 predict
    // the wrong forcing and cost: measured J 19.6 / 18.9 against the optimum's 9.72, controls
    // off by 2.9 / 4.6.
    CHECK(std::abs(run.cost - summary.final_cost) <= 1e-8 * summary.final_cost);
    CHECK((run.controls - open_loop.trajectory().controls).cwiseAbs().maxCoeff() < 1e-8);
    CHECK((run.states - open_loop.trajectory().states.rightCols(N + 1)).cwiseAbs().maxCoeff() <
          1e-8);
  }
}

TEST_CASE("mpc time: ShiftedInTime evaluates step i at exactly (s + i) dt", "[mpc][time]") {
  const Problem model = TimeVaryingLinear(10);
  const auto origin = std::make_shared<TimeOrigin>();
  const Problem shifted = ShiftedInTime(model, origin);
  const Vector u = Vector::Constant(1, 0.3);
  Matrix window = Matrix::Random(2, 2);  // oldest first
  Vector a(2), b(2);
  for (int s : {0, 3, 17})
    for (int i : {0, 1, 7}) {
      origin->step = s;
      const WindowView at_i(window.col(1).data(), 2, 1, i * 0.1);
      const WindowView absolute(window.col(1).data(), 2, 1, (s + i) * 0.1);
      shifted.dynamics->Next(at_i, u, a, nullptr);
      model.dynamics->Next(absolute, u, b, nullptr);
      CHECK(a == b);  // the same double t: (s + i) * dt, not i dt + s dt
      CHECK(shifted.stage_cost->Value(at_i, u, nullptr) ==
            model.stage_cost->Value(absolute, u, nullptr));
    }
}

TEST_CASE("mpc time: the network observer predicts with the time of each step", "[mpc][time]") {
  // z1 is measured; the hidden z2 integrates t: z2_{i+1} = z2_i + t_i, so z2_s = dt s(s-1)/2
  // (with t = 0 at every step, as the observer had it, z2 stays 0).
  expr::ModelSpec spec;
  spec.kind = expr::ModelSpec::Kind::kDiscrete;
  spec.states = {"z1", "z2"};
  spec.controls = {"u"};
  spec.equations = {{"z1", "z1 + u"}, {"z2", "z2 + t"}};
  const auto network = expr::CompileModel(spec);
  const auto observation = std::make_shared<HeadObservation>(2, 1);
  const double dt = 0.1;
  const int steps = 6;
  for (const ObserverCorrection correction :
       {ObserverCorrection::kReplace, ObserverCorrection::kKalman}) {
    NetworkObserverSettings settings;
    settings.correction = correction;
    settings.noise.hidden_process = settings.noise.visible_process = settings.noise.initial = 0;
    settings.noise.measurement = 1e-6;
    NetworkObserver observer(network, observation, Matrix::Zero(2, 1), steps, settings, dt);
    observer.Reset(Vector::Zero(2));
    for (int i = 0; i < steps; ++i) observer.Advance(Vector::Zero(1), Vector::Zero(2));
    // The filter has no variance to move z2 with (initial 0, no process noise on z2), so z2 is
    // the prediction alone: the sum of i dt for i < 6, exact to rounding (a few ulps).
    CHECK(observer.state(steps)[1] == Approx(dt * steps * (steps - 1) / 2).epsilon(1e-12));
  }
}

}  // namespace
}  // namespace test
}  // namespace ddpd
