// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// A running estimate of a learned network's full state (visible and hidden units) while it
// drives a plant that shows only an observation y = h(x_plant) of itself (plants/observation.hpp):
//   z_0            = the network's initial window, with its visible part set to h(x_0)
//   z_{i+1}        = f_net(z_i, ..., z_{i-k}, u_i)       advanced with the applied control
//   z_{i+1}[0:dim] = h(x^plant_{i+1})                     the visible states replaced by the
//   measurement
// The hidden units are never measured: they follow the measured visible history through the
// network's own recurrence (the network was trained that way: its hidden state is what its
// visible inputs made it). The window (z_i, ..., z_{i-k}) is then a full network state, so a
// policy's gains of every state (hidden ones included) can act on z - zbar, and an MPC re-solve
// can start from it.
//
// Correction kKalman replaces the last line by an extended Kalman filter on the window
// (sim/window_kalman_filter.hpp): every unit of the window, hidden ones included, moves by its
// covariance with the measured error. On a plant that differs from the one the network learned
// (more damping, a longer pendulum), replacing the visible units leaves the hidden velocity on
// the network's own dynamics; the filter pulls it towards what the measurements say.
//
// Generic over the observation and the network: the first dim() states of the network are the
// observation's coordinates (as for training, train/sequence_data). Sized once; Reset and
// Advance allocate nothing.

#include <memory>

#include "ddpd/core/window.hpp"
#include "ddpd/model/delayed_dynamics.hpp"
#include "ddpd/plants/observation.hpp"
#include "ddpd/sim/window_kalman_filter.hpp"

namespace ddpd {

class NetworkObserver {
 public:
  // network_history: n x (k+1), newest first (the network's initial window, e.g. its rest
  // window); steps: how many Advance calls a run makes at most; time_step: the network's dt,
  // the step from z_i is evaluated at t = i time_step (the plant's time at step i). Throws
  // std::invalid_argument when the observation does not fit the network (dim > n) or the history
  // has the wrong size.
  NetworkObserver(std::shared_ptr<const DelayedDynamics> network,
                  std::shared_ptr<const Observation> observation, const Matrix& network_history,
                  int steps, const NetworkObserverSettings& settings = {}, double time_step = 0);

  // Starts a run at time 0 from the plant's state x_0.
  void Reset(ConstVectorRef plant_state);
  // One plant step: u_i was applied at time i = time(), the plant is now at x_{i+1}.
  void Advance(ConstVectorRef control, ConstVectorRef plant_state_next);

  int time() const { return time_; }
  int state_dim() const { return static_cast<int>(states_.rows()); }
  int num_delays() const { return k_; }
  // z_t for -k <= t <= time().
  Eigen::Block<const Matrix, Eigen::Dynamic, 1, true> state(int t) const {
    return states_.col(t + k_);
  }
  // (z_t, ..., z_{t-k}) into window (n x (k+1), newest first).
  void Window(int t, MatrixRef window) const;

 private:
  std::shared_ptr<const DelayedDynamics> network_;
  std::shared_ptr<const Observation> observation_;
  std::unique_ptr<ModelScratch> scratch_;
  std::unique_ptr<ObservationScratch> observation_scratch_;
  Matrix history_;  // the initial window, oldest first
  Matrix states_;   // n x (steps + 1 + k), column c = z_{c-k}
  Vector observed_;
  std::unique_ptr<WindowKalmanFilter> filter_;  // kKalman only
  int k_ = 0, time_ = 0;
  double time_step_ = 0;
};

}  // namespace ddpd
