// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Rollouts. The closed-loop one is the forward pass of eq:forwardpassdelay:
//   u_hat_i = u_i + alpha d_i + sum_j K_j(i) (x_hat_{i-j} - x_{i-j}),  x_hat_{i+1} = f(w_hat_i,
//   u_hat_i)
// Deviations before time 0 are zero (the history is given), so those blocks are skipped.
// With control bounds (Problem::control_bounds) u_hat_i is clamped into the box.
// Both return false as soon as a state, a control or the cost stops being finite.

#include "ddpd/solver/trajectory.hpp"

namespace ddpd {

// Scratch for rollouts, sized once.
struct RolloutWorkspace {
  explicit RolloutWorkspace(const Problem& problem);
  std::unique_ptr<ModelScratch> scratch;
  CostScratches costs;
  Vector deviation;  // n
  Vector control;    // m
};

// Rolls out traj.controls from the history; sets traj.states (times >= 1) and traj.cost.
bool RolloutOpenLoop(const Problem& problem, Trajectory& traj, RolloutWorkspace& ws);

// Rolls out the policy around nominal into candidate (controls and states).
bool RolloutClosedLoop(const Problem& problem, const Trajectory& nominal, const Policy& policy,
                       double alpha, Trajectory& candidate, RolloutWorkspace& ws);

// J of a trajectory whose states are already consistent with its controls.
double TrajectoryCost(const Problem& problem, const Trajectory& traj, RolloutWorkspace& ws);

}  // namespace ddpd
