// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Runs a ClosedLoopPolicy on a plant, with Wiener process noise on every state:
//   x_{i+1} = f_plant(w_i, u_i) + xi_i,   xi_i ~ N(0, (sigma sqrt(dt))^2 I)   (paper Sec. IV)
// Samples run in parallel; sample s draws from NormalStream(seed, s), so results do not depend
// on the thread count. A sample whose state leaves the divergence bound (or stops being
// finite) is stopped and flagged; its partial trajectory is kept, its cost is not.

#include <cstdint>
#include <vector>

#include "ddpd/model/control_bounds.hpp"
#include "ddpd/model/problem.hpp"
#include "ddpd/sim/closed_loop_policy.hpp"
#include "ddpd/sim/divergence_bound.hpp"

namespace ddpd {

struct SimulationOptions {
  int samples = 1;
  uint64_t seed = 0;
  double noise_sigma = 0;  // sigma; per step std is sigma * sqrt(dt)
  double divergence_bound =
      kDefaultDivergenceBound;  // max |x|_inf before a sample counts as diverged
  int threads = 0;              // 0: all hardware threads
  // Non-empty: the closed-loop control ubar + sum K dx is clamped into this box (the actuator
  // saturates at the limits the policy was solved with).
  ControlBounds saturation;
};

struct SampleOutcome {
  Matrix states;            // n x (N+1), times 0..N (valid up to steps_completed)
  Matrix controls;          // m x N
  int steps_completed = 0;  // controls applied; N unless diverged
  bool diverged = false;
  double cost = 0;  // J under the plant problem's cost (only if not diverged)
};

// plant: dynamics, cost, horizon, dt and initial history of the plant. The policy must have
// the plant's n and m and a horizon >= the plant's (checked: std::invalid_argument).
// With an observation (dim > 0) the policy's n may differ from the plant's: see PlantObservation.
std::vector<SampleOutcome> SimulatePolicy(const Problem& plant, const ClosedLoopPolicy& policy,
                                          const SimulationOptions& options,
                                          const PlantObservation& observation = {});

struct StateStatistics {            // per time step i = 0..N over the samples that did not diverge
  Matrix mean, std_dev, std_error;  // n x (N+1)
  int count = 0;
};
StateStatistics ComputeStatistics(const std::vector<SampleOutcome>& samples);

// Linear-interpolated percentile (p in [0, 100]) of values (copied and sorted).
double Percentile(std::vector<double> values, double p);

}  // namespace ddpd
