// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Trajectory and policy storage, sized once per problem.
//   states:   n x (N + 1 + k); column c is x at time c - k (history first, oldest first)
//   controls: m x N
//   policy:   feedforward d_i (m x N), gains K_j(i) as one m x n(k+1) matrix per step whose
//             column block j multiplies x_{i-j} - xbar_{i-j} (eq:forwardpassdelay)

#include <vector>

#include "ddpd/model/problem.hpp"

namespace ddpd {

struct Trajectory {
  Matrix states;
  Matrix controls;
  double cost = 0;
  double time_step = 1.0;  // dt: window(i) is at time t_i = i dt

  Trajectory() = default;
  explicit Trajectory(const Problem& problem);  // with the problem's initial history

  // Writes x_0, x_{-1}, ..., x_{-k} from history's columns (n x (k+1), newest first).
  void SetHistory(const Matrix& history);

  int num_delays() const { return static_cast<int>(states.cols() - controls.cols() - 1); }
  // x_i for i in -k..N.
  Eigen::Block<Matrix, Eigen::Dynamic, 1, true> state(int i) {
    return states.col(i + num_delays());
  }
  Eigen::Block<const Matrix, Eigen::Dynamic, 1, true> state(int i) const {
    return states.col(i + num_delays());
  }
  WindowView window(int i) const {
    return WindowView(states.data() + (i + num_delays()) * states.rows(),
                      static_cast<int>(states.rows()), num_delays(), i * time_step);
  }
};

struct Policy {
  Matrix feedforward;
  Matrix control_gradient;  // Q_u of the backward pass at each step (m x N): dJ/du_i at d = 0
  std::vector<Matrix> gains;

  Policy() = default;
  explicit Policy(const Problem& problem);
};

}  // namespace ddpd
