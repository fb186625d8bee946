// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/solver/trajectory.hpp"

#include "ddpd/solver/workspace_size.hpp"

namespace ddpd {

Trajectory::Trajectory(const Problem& p)
    : states(Matrix::Zero(p.state_dim(), p.horizon + 1 + p.num_delays())),
      controls(Matrix::Zero(p.control_dim(), p.horizon)),
      time_step(p.time_step) {
  SetHistory(p.initial_history);
}

WorkspaceSize TrajectoryWorkspace(const SolverDimensions& d) {
  return {d.n * (d.horizon + 1 + d.k) + d.m * d.horizon, 0, 2};
}

void Trajectory::SetHistory(const Matrix& history) {
  for (int j = 0; j <= num_delays(); ++j) state(-j) = history.col(j);
}

Policy::Policy(const Problem& p)
    : feedforward(Matrix::Zero(p.control_dim(), p.horizon)),
      control_gradient(Matrix::Zero(p.control_dim(), p.horizon)),
      gains(p.horizon, Matrix::Zero(p.control_dim(), p.state_dim() * (p.num_delays() + 1))) {}

WorkspaceSize PolicyWorkspace(const SolverDimensions& d) {
  return {2 * d.m * d.horizon + d.horizon * d.m * d.window(), d.horizon * sizeof(Matrix),
          2 + d.horizon + 1};
}

}  // namespace ddpd
