// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Linear delayed dynamics x_{i+1} = sum_j A_j x_{i-j} + B u_i + c, j = 0..k, k = len(A) - 1.
// Blocks whose A_j is exactly zero are inactive. The Hessian contraction is zero.

#include <vector>

#include "ddpd/model/delayed_dynamics.hpp"

namespace ddpd {

class LinearDelayedDynamics final : public DelayedDynamics {
 public:
  // lag_matrices: A_0..A_k, each n x n; input: n x m; offset: n (may be empty = zero).
  LinearDelayedDynamics(std::vector<Matrix> lag_matrices, Matrix input, Vector offset);

  int state_dim() const override { return static_cast<int>(input_.rows()); }
  int control_dim() const override { return static_cast<int>(input_.cols()); }
  int num_delays() const override { return static_cast<int>(lag_matrices_.size()) - 1; }
  const std::vector<int>& active_blocks() const override { return active_; }

  void Next(const WindowView& w, ConstVectorRef u, VectorRef next,
            ModelScratch* scratch) const override;
  void Jacobian(const WindowView& w, ConstVectorRef u, MatrixRef jacobian,
                ModelScratch* scratch) const override;
  void HessianContraction(const WindowView& w, ConstVectorRef u, ConstVectorRef lambda,
                          MatrixRef hessian, ModelScratch* scratch) const override;

 private:
  std::vector<Matrix> lag_matrices_;
  Matrix input_;
  Vector offset_;
  std::vector<int> active_;
  Matrix jacobian_;  // constant: [A_{a_0} ... A_{a_{A-1}} B]
};

}  // namespace ddpd
