// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/sim/window_kalman_filter.hpp"

#include <stdexcept>

namespace ddpd {

WindowKalmanFilter::WindowKalmanFilter(const DelayedDynamics& model, int measured_dim,
                                       const KalmanNoise& noise)
    : model_(model),
      noise_(noise),
      n_(model.state_dim()),
      k_(model.num_delays()),
      d_(measured_dim),
      innovation_llt_(measured_dim) {
  if (d_ < 1 || d_ > n_) throw std::invalid_argument("Kalman filter: measured_dim must be in 1..n");
  if (!(noise.hidden_process >= 0 && noise.visible_process >= 0 && noise.measurement >= 0 &&
        noise.initial >= 0))
    throw std::invalid_argument("Kalman filter: variances must be >= 0");
  const int N = n_ * (k_ + 1);
  jacobian_ = Matrix::Zero(n_, model.stacked_dim());
  state_row_ = Matrix::Zero(n_, N);
  row_product_ = Matrix::Zero(n_, N);
  product_ = Matrix::Zero(N, N);
  covariance_ = Matrix::Zero(N, N);
  gain_ = Matrix::Zero(N, d_);
  innovation_covariance_ = Matrix::Zero(d_, d_);
  innovation_ = Vector::Zero(d_);
  correction_ = Vector::Zero(N);
}

void WindowKalmanFilter::Reset() {
  covariance_.setZero();
  covariance_.diagonal().setConstant(noise_.initial);
}

bool WindowKalmanFilter::Step(const WindowView& window, ConstVectorRef control,
                              MatrixRef next_window, ConstVectorRef measurement,
                              ModelScratch* scratch) {
  model_.Jacobian(window, control, jacobian_, scratch);
  const auto& blocks = model_.active_blocks();
  for (size_t a = 0; a < blocks.size(); ++a)
    state_row_.middleCols(blocks[a] * n_, n_) = jacobian_.middleCols(a * n_, n_);
  // P⁻ = A P Aᵀ + Q. A is F (the state row) over a shift, so only F P is a product:
  //   P⁻ = [ F P Fᵀ          (F P)[:, :N-n]  ]
  //        [ (F P)[:, :N-n]ᵀ  P[:N-n, :N-n]   ]
  // (2 n N² flops instead of the 4 N³ of two dense products). Built in product_, then swapped
  // in: the swap exchanges the buffers, it allocates and copies nothing.
  const int N = static_cast<int>(covariance_.rows()), shifted = N - n_;
  row_product_.noalias() = state_row_ * covariance_;
  product_.bottomRightCorner(shifted, shifted) = covariance_.topLeftCorner(shifted, shifted);
  product_.topRightCorner(n_, shifted) = row_product_.leftCols(shifted);
  product_.bottomLeftCorner(shifted, n_) = row_product_.leftCols(shifted).transpose();
  product_.topLeftCorner(n_, n_).noalias() = row_product_ * state_row_.transpose();
  covariance_.swap(product_);
  covariance_.diagonal().head(d_).array() += noise_.visible_process;
  covariance_.diagonal().segment(d_, n_ - d_).array() += noise_.hidden_process;

  innovation_covariance_ = covariance_.topLeftCorner(d_, d_);
  innovation_covariance_.diagonal().array() += noise_.measurement;
  innovation_llt_.compute(innovation_covariance_);
  if (innovation_llt_.info() != Eigen::Success) return false;
  // K = P⁻ Hᵀ S⁻¹ with S = L Lᵀ: from the right, first by Lᵀ, then by L.
  gain_ = covariance_.leftCols(d_);
  innovation_llt_.matrixU().solveInPlace<Eigen::OnTheRight>(gain_);
  innovation_llt_.matrixL().solveInPlace<Eigen::OnTheRight>(gain_);
  innovation_ = measurement - next_window.col(k_).head(d_);
  correction_.noalias() = gain_ * innovation_;
  for (int j = 0; j <= k_; ++j) next_window.col(k_ - j) += correction_.segment(j * n_, n_);
  // P = P⁻ − K H P⁻, kept symmetric against rounding drift over many steps.
  product_.noalias() = gain_ * covariance_.topRows(d_);
  covariance_ -= product_;
  product_ = covariance_.transpose();
  covariance_ = 0.5 * (covariance_ + product_);
  return true;
}

}  // namespace ddpd
