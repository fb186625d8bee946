// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// A problem whose trajectories start at step s instead of 0: the model and the costs see the
// window of step i at the absolute time t = (s + i) dt, so that a re-solve of a time-varying
// problem (a model or cost that reads t) from the plant's state at step s predicts the times the
// plant will actually be at. The solver's trajectories label window i with t = i dt; the
// wrappers recover i from it (t / dt rounded) and evaluate at (s + i) dt, so the times are
// exactly those of the open loop's trajectory (not i dt + s dt, which can differ in the last
// bit and flip a comparison such as t >= 0.5).
//
// The start step is shared by the dynamics and both costs of one ShiftedInTime problem and
// changed between solves by the one thread that owns it (set before a Solve, never during one).

#include <memory>

#include "ddpd/model/problem.hpp"

namespace ddpd {

struct TimeOrigin {
  int step = 0;  // s: the step of x_0
};

// problem with its dynamics and costs seeing t = (origin->step + i) dt (dt = time_step).
// Scratch (CreateScratch) is the wrapped model's and costs' own.
Problem ShiftedInTime(const Problem& problem, std::shared_ptr<const TimeOrigin> origin);

}  // namespace ddpd
