#include "ddpd/solver/trajectory.hpp"

namespace ddpd {

Trajectory::Trajectory(const Problem& p)
    : states(Matrix::Zero(p.state_dim(), p.horizon + 1 + p.num_delays())),
      controls(Matrix::Zero(p.control_dim(), p.horizon)),
      time_step(p.time_step) {
  SetHistory(p.initial_history);
}

void Trajectory::SetHistory(const Matrix& history) {
  for (int j = 0; j <= num_delays(); ++j) state(-j) = history.col(j);
}

Policy::Policy(const Problem& p)
    : feedforward(Matrix::Zero(p.control_dim(), p.horizon)),
      control_gradient(Matrix::Zero(p.control_dim(), p.horizon)),
      gains(p.horizon, Matrix::Zero(p.control_dim(), p.state_dim() * (p.num_delays() + 1))) {}

}  // namespace ddpd
