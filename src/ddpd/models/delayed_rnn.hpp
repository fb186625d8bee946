// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The delayed recurrent network of the paper (eq:nn) as DelayedDynamics:
//   h_j     = tanh(W_j x_{i-j} + b_j),                      j = 0..k   (n each)
//   s       = W_u u_i + b_u + sum_j h_j                                 (n)
//   x_{i+1} = y = tanh(s)                                               (n)
// over the augmented state x = [visible; hidden]. Every lag block is active: A = k+1, and the
// stacked variable is z = (x_i, x_{i-1}, ..., x_{i-k}, u_i) of size (k+1) n + m.
//
// Derivatives (D_j = diag(1 - h_j^2), D_y = diag(1 - y^2)):
//   f_{x^j} = D_y D_j W_j  (n x n),   f_u = D_y W_u  (n x m)
//   lambda . f_zz = G^T diag(-2 lambda o y o (1 - y^2)) G
//                 + blockdiag_j( W_j^T diag(lambda o (1 - y^2) o (-2 h_j o (1 - h_j^2))) W_j )
// with G = ds/dz = [D_0 W_0, ..., D_k W_k, W_u] (n x ((k+1) n + m)). Derivation: for each
// output p, d2 y_p = -2 y_p (1 - y_p^2) ds_p ds_p^T + (1 - y_p^2) d2 s_p, and s_p depends on
// x^j only through h_{j,p}, whose Hessian is -2 h_{j,p} (1 - h_{j,p}^2) W_j[p,:]^T W_j[p,:]
// (zero across different blocks and in u). Both terms are matrix products; the rank-3 tensor
// is never formed, and only their lower triangles are computed (the upper one is a copy).
//
// Evaluation allocates nothing on the heap when given the scratch of CreateScratch() (the
// solver always does). With a null scratch a temporary one is made (allocates), for callers
// outside the solver's hot loops.

#include <memory>
#include <vector>

#include "ddpd/model/delayed_dynamics.hpp"
#include "ddpd/models/rnn_forward.hpp"
#include "ddpd/models/rnn_weights.hpp"

namespace ddpd {

class DelayedRnnDynamics final : public DelayedDynamics {
 public:
  // Throws std::invalid_argument with RnnWeights::Validate()'s text if the weights are invalid.
  // tanh: std::tanh by default (ddpd solve); RnnTanh::kFast is the trainer's, with which Next
  // reproduces training's rollout (train::RolloutNetwork) to the bit in a build without FMA
  // (rnn_forward.hpp).
  explicit DelayedRnnDynamics(RnnWeights weights, RnnTanh tanh = RnnTanh::kStd);

  int state_dim() const override { return weights_.state_dim; }
  int control_dim() const override { return weights_.control_dim; }
  int num_delays() const override { return weights_.delay_steps; }
  const std::vector<int>& active_blocks() const override { return active_; }
  std::unique_ptr<ModelScratch> CreateScratch() const override;

  // next (n) = f(w, u); w has k+1 blocks of n, u has m entries.
  void Next(const WindowView& w, ConstVectorRef u, VectorRef next,
            ModelScratch* scratch) const override;
  // jacobian: n x ((k+1) n + m), columns [f_{x^0} ... f_{x^k} f_u].
  void Jacobian(const WindowView& w, ConstVectorRef u, MatrixRef jacobian,
                ModelScratch* scratch) const override;
  // lambda (n); hessian: ((k+1) n + m) square, exactly symmetric.
  void HessianContraction(const WindowView& w, ConstVectorRef u, ConstVectorRef lambda,
                          MatrixRef hessian, ModelScratch* scratch) const override;

  const RnnWeights& weights() const { return weights_; }
  int visible_dim() const { return weights_.visible_dim; }

 private:
  RnnWeights weights_;
  RnnTanh tanh_;
  std::vector<int> active_;  // 0..k
};

// The network's window at rest, the convention shared by training and the swing-up: every one
// of the k+1 blocks is [visible_rest; 0] (hidden units at 0). Training starts every sequence
// from this window (train/rnn_trainer.hpp), so a solve that starts from it starts where the
// network has learned to be. visible_rest (visible_dim) is e.g. PendulumObservation(p, 0), the
// hanging pendulum. Returns n x (k+1), column j = x_{-j} (all equal). Throws
// std::invalid_argument if visible_rest has the wrong size.
Matrix RnnRestHistory(const RnnWeights& weights, const Vector& visible_rest);

}  // namespace ddpd
