// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/models/delayed_rnn.hpp"

#include <stdexcept>

namespace ddpd {
namespace {

// Buffers sized once for one network (n states, m controls, k+1 blocks), so that Next, Jacobian
// and HessianContraction only write into existing storage.
struct RnnScratch final : ModelScratch {
  RnnScratch(int n, int m, int blocks)
      : lag_outputs(n, blocks),
        output(n),
        output_slope(n),
        diagonal(n),
        stacked_input_jacobian(n, blocks * n + m),
        weighted_input_jacobian(n, blocks * n + m),
        weighted_lag(n, n) {}
  Matrix lag_outputs;              // n x (k+1): column j = h_j
  Vector output;                   // n: y = tanh(s) (s itself is built in place here)
  Vector output_slope;             // n: 1 - y^2
  Vector diagonal;                 // n: a diagonal weight being applied
  Matrix stacked_input_jacobian;   // n x ((k+1) n + m): G = ds/dz
  Matrix weighted_input_jacobian;  // n x ((k+1) n + m): diag(c) G
  Matrix weighted_lag;             // n x n: diag(e_j) W_j
};

}  // namespace

DelayedRnnDynamics::DelayedRnnDynamics(RnnWeights weights, RnnTanh tanh)
    : weights_(std::move(weights)), tanh_(tanh) {
  const std::string why = weights_.Validate();
  if (!why.empty()) throw std::invalid_argument("DelayedRnnDynamics: invalid weights: " + why);
  for (int j = 0; j <= weights_.delay_steps; ++j) active_.push_back(j);
}

std::unique_ptr<ModelScratch> DelayedRnnDynamics::CreateScratch() const {
  return std::make_unique<RnnScratch>(state_dim(), control_dim(), num_delays() + 1);
}

namespace {

// Fills s.lag_outputs (h_j), s.output (y) and s.output_slope (1 - y^2) at (w, u), through the
// forward pass shared with training (rnn_forward.hpp).
void Forward(const RnnWeights& net, RnnTanh tanh, const WindowView& w, ConstVectorRef u,
             RnnScratch& s) {
  const int blocks = net.delay_steps + 1;
  for (int j = 0; j < blocks; ++j)
    RnnLagActivation(tanh, net.lag_weights[j], net.lag_biases[j], w.block(j), s.lag_outputs.col(j));
  RnnOutput(
      tanh, net.input_weight, net.input_bias, u, blocks,
      [&](int j) { return s.lag_outputs.col(j); }, s.output);
  s.output_slope = 1.0 - s.output.array().square();
}

// The scratch to use: the caller's, or a temporary one (allocates) when none was given.
RnnScratch& ScratchOf(ModelScratch* given, std::unique_ptr<ModelScratch>& fallback,
                      const DelayedRnnDynamics& model) {
  if (given) return *static_cast<RnnScratch*>(given);
  fallback = model.CreateScratch();
  return *static_cast<RnnScratch*>(fallback.get());
}

}  // namespace

void DelayedRnnDynamics::Next(const WindowView& w, ConstVectorRef u, VectorRef next,
                              ModelScratch* scratch) const {
  std::unique_ptr<ModelScratch> fallback;
  RnnScratch& s = ScratchOf(scratch, fallback, *this);
  Forward(weights_, tanh_, w, u, s);
  next = s.output;
}

void DelayedRnnDynamics::Jacobian(const WindowView& w, ConstVectorRef u, MatrixRef jacobian,
                                  ModelScratch* scratch) const {
  std::unique_ptr<ModelScratch> fallback;
  RnnScratch& s = ScratchOf(scratch, fallback, *this);
  Forward(weights_, tanh_, w, u, s);
  const int n = state_dim(), m = control_dim();
  for (int j = 0; j <= num_delays(); ++j) {
    // f_{x^j} = diag((1 - y^2) o (1 - h_j^2)) W_j.
    s.diagonal = s.output_slope.array() * (1.0 - s.lag_outputs.col(j).array().square());
    jacobian.middleCols(j * n, n).noalias() = s.diagonal.asDiagonal() * weights_.lag_weights[j];
  }
  jacobian.rightCols(m).noalias() = s.output_slope.asDiagonal() * weights_.input_weight;
}

void DelayedRnnDynamics::HessianContraction(const WindowView& w, ConstVectorRef u,
                                            ConstVectorRef lambda, MatrixRef hessian,
                                            ModelScratch* scratch) const {
  std::unique_ptr<ModelScratch> fallback;
  RnnScratch& s = ScratchOf(scratch, fallback, *this);
  Forward(weights_, tanh_, w, u, s);
  const int n = state_dim(), m = control_dim(), blocks = num_delays() + 1;
  const int size = blocks * n + m;

  // Outer term G^T diag(c) G with c = -2 lambda o y o (1 - y^2) and G = [D_0 W_0, ..., D_k W_k,
  // W_u]: only its lower triangle is computed (one triangular product, half the multiply-adds
  // of the full square), the upper one is mirrored at the end.
  Matrix& G = s.stacked_input_jacobian;
  for (int j = 0; j < blocks; ++j) {
    s.diagonal = 1.0 - s.lag_outputs.col(j).array().square();
    G.middleCols(j * n, n).noalias() = s.diagonal.asDiagonal() * weights_.lag_weights[j];
  }
  G.rightCols(m) = weights_.input_weight;
  s.diagonal = -2.0 * lambda.array() * s.output.array() * s.output_slope.array();
  s.weighted_input_jacobian.noalias() = s.diagonal.asDiagonal() * G;
  hessian.triangularView<Eigen::Lower>() = G.transpose() * s.weighted_input_jacobian;

  // Inner terms, one per lag block, on the diagonal blocks only (tanh of a lag activation has no
  // cross-block curvature): W_j^T diag(lambda o (1 - y^2) o (-2 h_j o (1 - h_j^2))) W_j, lower
  // triangle again.
  for (int j = 0; j < blocks; ++j) {
    const auto h = s.lag_outputs.col(j).array();
    s.diagonal = lambda.array() * s.output_slope.array() * (-2.0 * h * (1.0 - h.square()));
    s.weighted_lag.noalias() = s.diagonal.asDiagonal() * weights_.lag_weights[j];
    hessian.block(j * n, j * n, n, n).triangularView<Eigen::Lower>() +=
        weights_.lag_weights[j].transpose() * s.weighted_lag;
  }

  // Exactly symmetric by construction (the backward pass adds it to symmetric Q blocks and reads
  // both triangles): the upper triangle is a copy of the lower one.
  for (int c = 1; c < size; ++c)
    for (int r = 0; r < c; ++r) hessian(r, c) = hessian(c, r);
}

Matrix RnnRestHistory(const RnnWeights& weights, const Vector& visible_rest) {
  if (visible_rest.size() != weights.visible_dim)
    throw std::invalid_argument("RnnRestHistory: the visible rest state must have visible_dim = " +
                                std::to_string(weights.visible_dim) + " entries");
  Vector rest = Vector::Zero(weights.state_dim);
  rest.head(weights.visible_dim) = visible_rest;
  return rest.replicate(1, weights.delay_steps + 1);
}

}  // namespace ddpd
