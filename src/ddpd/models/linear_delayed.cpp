// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/models/linear_delayed.hpp"

#include <stdexcept>

namespace ddpd {

LinearDelayedDynamics::LinearDelayedDynamics(std::vector<Matrix> lag_matrices, Matrix input,
                                             Vector offset)
    : lag_matrices_(std::move(lag_matrices)), input_(std::move(input)), offset_(std::move(offset)) {
  const Eigen::Index n = input_.rows();
  if (lag_matrices_.empty()) throw std::invalid_argument("linear model: A needs at least A_0");
  if (offset_.size() == 0) offset_ = Vector::Zero(n);
  if (offset_.size() != n) throw std::invalid_argument("linear model: c must have n entries");
  for (size_t j = 0; j < lag_matrices_.size(); ++j) {
    const Matrix& A = lag_matrices_[j];
    if (A.rows() != n || A.cols() != n)
      throw std::invalid_argument("linear model: every A_j must be n x n with n = rows of B");
    if ((A.array() != 0.0).any()) active_.push_back(static_cast<int>(j));
  }
  jacobian_.resize(n, static_cast<Eigen::Index>(active_.size()) * n + input_.cols());
  for (size_t a = 0; a < active_.size(); ++a)
    jacobian_.middleCols(static_cast<Eigen::Index>(a) * n, n) = lag_matrices_[active_[a]];
  jacobian_.rightCols(input_.cols()) = input_;
}

void LinearDelayedDynamics::Next(const WindowView& w, ConstVectorRef u, VectorRef next,
                                 ModelScratch*) const {
  next = offset_;
  next.noalias() += input_ * u;
  for (int j : active_) next.noalias() += lag_matrices_[j] * w.block(j);
}

void LinearDelayedDynamics::Jacobian(const WindowView&, ConstVectorRef, MatrixRef jacobian,
                                     ModelScratch*) const {
  jacobian = jacobian_;
}

void LinearDelayedDynamics::HessianContraction(const WindowView&, ConstVectorRef, ConstVectorRef,
                                               MatrixRef hessian, ModelScratch*) const {
  hessian.setZero();
}

}  // namespace ddpd
