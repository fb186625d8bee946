// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/models/quadratic_window_cost.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace ddpd {
namespace {

// 1/2 (x - t)^T P (x - t) (t empty = 0), written out so that no temporary is allocated: the
// forward pass calls this at every step of every line-search trial.
template <typename V>
double HalfQuadraticForm(const Matrix& P, const V& x, const Vector& t) {
  double sum = 0.0;
  const Eigen::Index n = x.size();
  for (Eigen::Index c = 0; c < n; ++c) {
    const double ec = t.size() ? x[c] - t[c] : x[c];
    double column = 0.0;
    for (Eigen::Index r = 0; r < n; ++r) column += P(r, c) * (t.size() ? x[r] - t[r] : x[r]);
    sum += column * ec;
  }
  return 0.5 * sum;
}

}  // namespace

QuadraticWindowCost::QuadraticWindowCost(Matrix state_weight, Matrix control_weight, Vector target,
                                         CostWindow window, int num_delays)
    : state_weight_(std::move(state_weight)),
      control_weight_(std::move(control_weight)),
      target_(std::move(target)),
      window_(window),
      num_delays_(num_delays),
      full_blocks_(num_delays) {
  if (state_weight_.rows() != state_weight_.cols() || target_.size() != state_weight_.rows())
    throw std::invalid_argument("QuadraticWindowCost: P must be n x n and the target n");
  if (control_weight_.rows() != control_weight_.cols())
    throw std::invalid_argument("QuadraticWindowCost: R must be square");
  weighted_target_ = state_weight_ * target_;
  const Matrix off_diagonal = state_weight_ - Matrix(state_weight_.diagonal().asDiagonal());
  state_weight_is_diagonal_ = (off_diagonal.array() == 0).all();
  state_weight_diagonal_ = state_weight_.diagonal();
}

QuadraticWindowCost::QuadraticWindowCost(Matrix state_weight, Matrix control_weight, Vector target,
                                         CostWindow window, int num_delays, double history_steps)
    : QuadraticWindowCost(std::move(state_weight), std::move(control_weight), std::move(target),
                          window, num_delays) {
  const double whole = std::floor(history_steps);
  if (!(history_steps > whole) || !(whole + 1 <= num_delays))
    throw std::invalid_argument(
        "QuadraticWindowCost: a fractional history needs floor(steps) + 1 <= num_delays");
  full_blocks_ = static_cast<int>(whole);
  partial_weight_ = history_steps - whole;
}

// Diagonal weights (the usual case, and every shipped config) cost n per block instead of n^2:
// the forward pass evaluates (k+1) blocks at every step of every line-search trial.
template <typename V>
double QuadraticWindowCost::HalfStateForm(const V& x) const {
  if (!state_weight_is_diagonal_) return HalfQuadraticForm(state_weight_, x, target_);
  double sum = 0.0;
  for (Eigen::Index r = 0; r < x.size(); ++r) {
    const double e = x[r] - target_[r];
    sum += state_weight_diagonal_[r] * e * e;
  }
  return 0.5 * sum;
}

double QuadraticWindowCost::Value(const WindowView& w, ConstVectorRef u, CostScratch*) const {
  double value = 0.0;
  for (int j = 0; j <= last_block(); ++j) value += HalfStateForm(w.block(j));
  if (has_partial_block()) value += partial_weight_ * HalfStateForm(w.block(last_block() + 1));
  if (control_weight_.size() > 0) value += HalfQuadraticForm(control_weight_, u, Vector());
  return value;
}

void QuadraticWindowCost::Derivatives(const WindowView& w, ConstVectorRef u, CostDerivatives& out,
                                      CostScratch*) const {
  // Plain loops over raw storage: the backward pass calls this at every step, and Eigen's
  // per-block assignments cost more than the few n-vectors and n x n copies they move.
  const int n = static_cast<int>(target_.size());
  const int blocks = static_cast<int>(out.state_gradient.cols());
  double* gradient = out.state_gradient.data();
  double* hessian = out.state_hessian.data();
  const double* t = target_.data();
  for (int j = 0; j <= last_block(); ++j) {
    const double* x = w.block(j).data();
    double* g = gradient + j * n;
    if (state_weight_is_diagonal_) {
      const double* p = state_weight_diagonal_.data();
      for (int r = 0; r < n; ++r) g[r] = p[r] * (x[r] - t[r]);
    } else {
      const double* p = state_weight_.data();
      const double* pt = weighted_target_.data();
      for (int r = 0; r < n; ++r) g[r] = -pt[r];
      for (int c = 0; c < n; ++c)
        for (int r = 0; r < n; ++r) g[r] += p[r + c * n] * x[c];
    }
    std::copy_n(state_weight_.data(), n * n, hessian + j * n * n);
  }
  int zero_from = last_block() + 1;
  if (has_partial_block()) {
    const int j = zero_from++;
    const double* x = w.block(j).data();
    double* g = gradient + j * n;
    double* h = hessian + j * n * n;
    const double* p = state_weight_.data();
    // theta P (x - x*), as a full product: this block is one per step, the diagonal shortcut
    // above buys nothing here.
    for (int r = 0; r < n; ++r) g[r] = 0.0;
    for (int c = 0; c < n; ++c)
      for (int r = 0; r < n; ++r) g[r] += p[r + c * n] * (x[c] - t[c]);
    for (int r = 0; r < n; ++r) g[r] *= partial_weight_;
    for (int e = 0; e < n * n; ++e) h[e] = partial_weight_ * p[e];
  }
  std::fill(gradient + zero_from * n, gradient + blocks * n, 0.0);
  out.cross_hessian.setZero();
  if (control_weight_.size() > 0) {
    out.control_gradient.noalias() = control_weight_.lazyProduct(u);
    out.control_hessian = control_weight_;
  }
}

bool QuadraticWindowCost::HasStateHessianBlock(int j) const {
  return j <= last_block() || (has_partial_block() && j == last_block() + 1);
}

}  // namespace ddpd
