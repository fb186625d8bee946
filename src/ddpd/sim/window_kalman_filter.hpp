// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// An extended Kalman filter on a delayed model's whole window, for the network observer
// (sim/network_observer.hpp). The filtered variable is the stacked window
//   X_i = (z_i, z_{i-1}, ..., z_{i-k})                       (N = n (k+1))
// whose step is X_{i+1} = (f(X_i, u_i), z_i, ..., z_{i-k+1}): linearised, a block companion
//   A = [ f_{x^0} ... f_{x^k} ]   (F: the model's Jacobian, inactive blocks zero)
//       [ I                0 ]
//       [    ...           0 ]
// Predict:  P⁻ = A P Aᵀ + Q,  Q = diag(q_v on the new state's visible units, q_h on its hidden
//           units, 0 on the shifted blocks: they are last step's estimates, not new states).
// Correct:  the measurement is the new state's first d units (the visible coordinates),
//           K = P⁻ Hᵀ (H P⁻ Hᵀ + r I)⁻¹,  X ← X⁻ + K (y − H X⁻),  P = P⁻ − K H P⁻.
// Why: the hidden units of a network trained on positions carry the velocity; replacing only
// the visible units lets the hidden ones follow the network's own dynamics, which differ from a
// mismatched plant's. The filter moves every unit (and the window's past states) by its
// covariance with the measured error, so the hidden units are pulled towards what the measured
// history says. Sized once; Reset and Step allocate nothing.

#include <Eigen/Cholesky>

#include "ddpd/core/window.hpp"
#include "ddpd/model/delayed_dynamics.hpp"
#include "ddpd/sim/network_observer_settings.hpp"

namespace ddpd {

class WindowKalmanFilter {
 public:
  // measured_dim: d, the visible units (the first d of each state), 1 <= d <= n.
  WindowKalmanFilter(const DelayedDynamics& model, int measured_dim, const KalmanNoise& noise);

  void Reset();  // P = p0 I
  // window: X_i (for the Jacobian), control: u_i; next_window: X⁻_{i+1} as n x (k+1) columns
  // stored oldest first (z_{i+1-k}, ..., z_{i+1}: the model's trajectory storage), corrected in
  // place; measurement: y_{i+1} (d). Returns false, leaving next_window as predicted, when the
  // innovation covariance is not positive definite (r = 0 and a singular P⁻).
  bool Step(const WindowView& window, ConstVectorRef control, MatrixRef next_window,
            ConstVectorRef measurement, ModelScratch* scratch);

  const Matrix& covariance() const { return covariance_; }

 private:
  const DelayedDynamics& model_;
  KalmanNoise noise_;
  int n_, k_, d_;
  Matrix jacobian_;     // n x (A n + m)
  Matrix state_row_;    // n x N: F, the companion's first block row (inactive blocks zero)
  Matrix row_product_;  // n x N: F P
  Matrix product_;      // N x N: P⁻ while it is built, then K H P⁻
  Matrix covariance_;   // N x N: P
  Matrix gain_;         // N x d: K
  Matrix innovation_covariance_;  // d x d
  Eigen::LLT<Matrix> innovation_llt_;
  Vector innovation_, correction_;
};

}  // namespace ddpd
