// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// How far a closed loop (a simulated sample, an MPC run) violates the hard constraints of the
// problem its controller was solved for: the constraints are functions of the problem's state
// window, so the loop's states must be in the problem's layout (the plant is the problem's
// model, or one with the same states; no observation map).

#include <vector>

#include "ddpd/model/problem.hpp"
#include "ddpd/sim/monte_carlo.hpp"

namespace ddpd {

// Per step i = 0..N of each sample (N = its controls' count), the largest violation of a hard
// constraint of problem imposed at i (max(g, 0) of an inequality, |g| of an equality; 0 where
// none is imposed), the problem's initial history before x_0. A terminal constraint is imposed
// at the loop's last step N. A diverged sample gets an empty vector. problem's horizon is
// ignored; problem must have constraints and the samples' state and control dimensions.
std::vector<Vector> ClosedLoopViolations(const Problem& problem,
                                         const std::vector<const SampleOutcome*>& samples);

}  // namespace ddpd
