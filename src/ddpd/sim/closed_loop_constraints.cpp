// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/sim/closed_loop_constraints.hpp"

#include <algorithm>

#include "ddpd/solver/constraint_table.hpp"

namespace ddpd {

std::vector<Vector> ClosedLoopViolations(const Problem& problem,
                                         const std::vector<const SampleOutcome*>& samples) {
  std::vector<Vector> violations(samples.size());
  if (samples.empty()) return violations;
  // Every sample of a run has the same length: one problem, trajectory and table serve all.
  Problem loop = problem;
  loop.horizon = static_cast<int>(samples.front()->controls.cols());
  Trajectory trajectory(loop);
  ConstraintScratches scratches(loop);
  ConstraintTable table;
  ResizeConstraintTable(loop, table);
  for (size_t s = 0; s < samples.size(); ++s) {
    const SampleOutcome& sample = *samples[s];
    if (sample.diverged || sample.controls.cols() != loop.horizon) continue;
    for (int i = 0; i <= loop.horizon; ++i) trajectory.state(i) = sample.states.col(i);
    trajectory.controls = sample.controls;
    EvaluateConstraints(loop, trajectory, scratches, table);
    Vector& worst = violations[s];
    worst = Vector::Zero(loop.horizon + 1);
    for (int i = 0; i <= loop.horizon; ++i)
      for (int c = 0; c < table.num_constraints(); ++c)
        if (loop.constraints[c].hard()) worst[i] = std::max(worst[i], table.Violation(loop, i, c));
  }
  return violations;
}

}  // namespace ddpd
