// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Receding-horizon control (MPC) with Delayed DDP: at every re-solve step i the problem is
// solved again from the plant's actual window (x_i, ..., x_{i-k}) as its history, warm-started
// from the previous plan shifted by the steps elapsed since it was made (its last control
// repeated to fill the horizon); the plan's first control is applied. Between re-solves
// (resolve_every > 1) the last plan runs as a closed-loop policy with its gains:
//   u_i = ubar_c + sum_{j <= c} K_j(c) (y_{i0+c-j} - ybar_{c-j}),   c = i - i0
// For a network model on a plant seen through an observation, the window and y are the
// network observer's estimate (sim/network_observer.hpp), so all gains (hidden units included)
// act. The plant steps as in sim/monte_carlo.hpp (Wiener noise from NormalStream(seed, sample):
// the same realisations as `simulate` with the same seed), with divergence detection.
//
// Time: the re-solve at step i sees its step c at the absolute time t = (i + c) dt (a model or
// cost that reads t predicts the times the plant will be at; sim/time_origin.hpp), as do the
// warm start's rollout and the plant.
//
// The first solve (i = 0, before the plant moves) runs the solver's own max_iterations, as an
// offline plan would; every later re-solve at most `max_iterations` (stopped through the
// iteration callback). Each worker thread sizes its solvers once (one, or one per horizon
// length for a shrinking horizon) and reuses them: a re-solve allocates nothing.
//
// Results do not depend on the thread count: sample s is computed by one thread from its own
// noise stream, and a Solve depends on its arguments alone (solver/solver.hpp).

#include <cstdint>
#include <functional>
#include <stdexcept>
#include <vector>

#include "ddpd/model/problem.hpp"
#include "ddpd/sim/closed_loop_policy.hpp"
#include "ddpd/sim/divergence_bound.hpp"
#include "ddpd/sim/monte_carlo.hpp"
#include "ddpd/solver/options.hpp"
#include "ddpd/solver/summary.hpp"
#include "ddpd/solver/trajectory.hpp"

namespace ddpd {

struct RecedingHorizonOptions {
  int steps = 1;           // closed-loop steps (the plant problem's horizon)
  int horizon = 1;         // prediction horizon H of each re-solve
  bool shrinking = false;  // true: the re-solve at i predicts min(H, steps - i) steps
  int resolve_every = 1;
  int max_iterations = 3;  // per re-solve after the first
  int samples = 1;
  uint64_t seed = 0;
  double noise_sigma = 0;
  double divergence_bound = kDefaultDivergenceBound;
  int threads = 0;  // 0: all hardware threads
};

struct ResolveRecord {
  int step = 0;  // i
  int horizon = 0;
  double solve_time_s = 0;  // wall clock (the solver's own)
  double solve_cpu_s =
      0;  // this thread's CPU time over the Solve call (not inflated by other load)
  int iterations = 0;
  // kStopped by the per-re-solve limit is reported as kIterationLimit.
  SolverStatus status = SolverStatus::kNoFiniteSolution;
  double predicted_cost = 0;  // J of the plan (its window's cost terms included)
};

struct MpcSampleOutcome {
  SampleOutcome run;  // plant states (times 0..steps), applied controls, divergence, cost
  std::vector<ResolveRecord> resolves;
  // >= 0: the step whose re-solve returned a plan that is not finite (the sample stopped
  // there); non_finite_plan is that re-solve's trajectory.
  int non_finite_step = -1;
  Trajectory non_finite_plan;
};

// Thrown by RunRecedingHorizon when a re-solve returns a plan (states, controls, feed-forward
// or gains) that is not finite: a derivative of the model or the cost is not finite along it
// (e.g. pow(x, x) at x = 0), so there is no policy to apply. The lowest such sample is
// reported, whatever the thread count.
class NonFinitePlanError : public std::runtime_error {
 public:
  NonFinitePlanError(int sample, int step, Trajectory plan);
  int sample, step;
  // The re-solve's trajectory; its window c is labelled c dt, the absolute time is step + c.
  Trajectory plan;
};

struct RecedingHorizonResult {
  std::vector<MpcSampleOutcome> samples;
  // The plan made at i = 0 (the same in every sample: the plant starts from its given history):
  // its states (model coordinates, times 0..h_0) are the reference of the final-state error.
  Matrix first_plan_states;
};

// Throws std::invalid_argument when the model, the plant and the options do not fit, and
// NonFinitePlanError when a re-solve's plan is not finite:
// model: the controller's problem (dynamics, cost, control bounds, initial history used by the
//        first solve only for a network observer's initial window), any horizon;
// initial_controls: m x (any N >= 1), the first solve's warm start (cut or its last column
//        repeated to the first horizon);
// plant: dynamics, cost, dt, initial history, horizon = options.steps;
// observation: empty when the model's state is the plant's; else a map and a network (the
//        model's dynamics) for the observer.
// progress(done): called (under a lock, from any worker) after each completed sample.
RecedingHorizonResult RunRecedingHorizon(const Problem& model, const SolverOptions& solver_options,
                                         const Matrix& initial_controls, const Problem& plant,
                                         const RecedingHorizonOptions& options,
                                         const PlantObservation& observation = {},
                                         const std::function<void(int done)>& progress = {});

// The horizon of the re-solve at step i.
inline int ResolveHorizon(const RecedingHorizonOptions& o, int i) {
  return o.shrinking ? std::min(o.horizon, o.steps - i) : o.horizon;
}

// The warm start of a re-solve: previous (m x h_prev) shifted left by elapsed steps, its last
// column repeated; into warm (m x h, preallocated).
void ShiftWarmStart(const Matrix& previous, int elapsed, MatrixRef warm);

// The warm start actually used after the first solve: the previous plan shifted by `elapsed`
// steps and run as a closed-loop policy on the model from warm's history (the new measured
// window), so that its open-loop rollout (the solver's first) starts on the plan's gains
// instead of drifting off it after a disturbance:
//   u_c = ubar_{c+e} + sum_j K_j(c+e) (x_{c-j} - xbar_{c+e-j}),   its last control repeated
// beyond the previous horizon, clamped into the model's control bounds. With no disturbance
// (the window on the previous plan) every deviation is zero and this is ShiftWarmStart.
// warm: the model's trajectory of the new horizon with its history set; fills its controls and
// states. false when the rollout stops being finite.
bool ClosedLoopWarmStart(const Problem& model, const Trajectory& previous, const Policy& policy,
                         int elapsed, Trajectory& warm, Vector& deviation, Vector& control,
                         ModelScratch* scratch);

}  // namespace ddpd
