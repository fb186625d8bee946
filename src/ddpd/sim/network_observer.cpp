// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/sim/network_observer.hpp"

#include <stdexcept>
#include <string>

namespace ddpd {

NetworkObserver::NetworkObserver(std::shared_ptr<const DelayedDynamics> network,
                                 std::shared_ptr<const Observation> observation,
                                 const Matrix& network_history, int steps,
                                 const NetworkObserverSettings& settings, double time_step)
    : network_(std::move(network)), observation_(std::move(observation)), time_step_(time_step) {
  if (!network_ || !observation_)
    throw std::invalid_argument("observer: a network and an observation are needed");
  const int n = network_->state_dim();
  k_ = network_->num_delays();
  if (observation_->dim() < 1 || observation_->dim() > n)
    throw std::invalid_argument("observer: the " + observation_->name() + " observation has " +
                                std::to_string(observation_->dim()) +
                                " coordinates, the network n = " + std::to_string(n));
  if (network_history.rows() != n || network_history.cols() != k_ + 1)
    throw std::invalid_argument("observer: the network's initial window must be n x (k+1)");
  if (steps < 0) throw std::invalid_argument("observer: steps must be >= 0");
  scratch_ = network_->CreateScratch();
  observation_scratch_ = observation_->CreateScratch();
  history_ = network_history.rowwise().reverse();
  states_ = Matrix::Zero(n, steps + 1 + k_);
  observed_ = Vector::Zero(observation_->dim());
  if (settings.correction == ObserverCorrection::kKalman)
    filter_ = std::make_unique<WindowKalmanFilter>(*network_, observation_->dim(), settings.noise);
}

void NetworkObserver::Reset(ConstVectorRef plant_state) {
  states_.leftCols(k_ + 1) = history_;
  time_ = 0;
  observation_->Map(plant_state, observed_, observation_scratch_.get());
  states_.col(k_).head(observed_.size()) = observed_;
  if (filter_) filter_->Reset();
}

void NetworkObserver::Advance(ConstVectorRef control, ConstVectorRef plant_state_next) {
  if (time_ + 1 + k_ >= states_.cols())
    throw std::out_of_range("observer: more steps than it was sized for");
  const int c = time_ + k_;  // column of z_i
  const WindowView window(states_.data() + c * states_.rows(), state_dim(), k_, time_ * time_step_);
  network_->Next(window, control, states_.col(c + 1), scratch_.get());
  observation_->Map(plant_state_next, observed_, observation_scratch_.get());
  // The filter refuses only a singular innovation covariance (measurement variance 0): then
  // the measurement is taken as exact, as kReplace does.
  if (!filter_ || !filter_->Step(window, control, states_.middleCols(c + 1 - k_, k_ + 1), observed_,
                                 scratch_.get()))
    states_.col(c + 1).head(observed_.size()) = observed_;
  ++time_;
}

void NetworkObserver::Window(int t, MatrixRef window) const {
  for (int j = 0; j <= k_; ++j) window.col(j) = states_.col(t - j + k_);
}

}  // namespace ddpd
