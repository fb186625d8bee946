#pragma once
// The forward pass of the delayed recurrent network (eq:nn), one code path for the model
// (DelayedRnnDynamics: one state per call) and the trainer (train/rnn_trainer.cpp: a shard of
// sequences side by side as columns):
//   a_j(x)  = tanh(W_j x + b_j)                              lag activation of block j
//   x_{i+1} = tanh(W_u u_i + b_u + sum_{j=0}^{k} a_j(x_{i-j}))
// The model computes a_j(x_{i-j}) at each step; the trainer computes every block's activation
// of a state at once (the stacked W_0; ...; W_k) and reads block j of it k+1 steps later. The
// operations and their order per entry are the same, so for the same tanh the two agree to
// the bit (tests/test_rnn_models.cpp).
//
// The tanh is a choice: std::tanh (the model's default) or the trainer's 1 - 2/(exp(2x) + 1),
// which Eigen vectorises (tanh dominates training's cost). They differ by ~1e-16 absolute.

#include "ddpd/core/window.hpp"

namespace ddpd {

enum class RnnTanh {
  kStd,  // std::tanh (what Eigen's array tanh computes for doubles)
  kExp   // 1 - 2 / (exp(2x) + 1), vectorised; exp overflowing to inf gives exactly 1
};

// values = tanh(values), entrywise, with the given tanh.
void RnnTanhInPlace(RnnTanh tanh, Eigen::Ref<Matrix> values);

// a = tanh(weight x + bias) column by column (weight: rows x n, x: n x columns).
template <typename Weight, typename States, typename Out>
void RnnLagActivation(RnnTanh tanh, const Weight& weight, const Vector& bias, const States& x,
                      Out&& a) {
  a.noalias() = weight * x;
  a.colwise() += bias;
  RnnTanhInPlace(tanh, a);
}

// out = tanh(input_weight u + input_bias + sum_{j < blocks} lag(j)), column by column;
// lag(j) is the activation a_j(x_{i-j}) (n x columns).
template <typename Controls, typename Lag, typename Out>
void RnnOutput(RnnTanh tanh, const Matrix& input_weight, const Vector& input_bias,
               const Controls& u, int blocks, Lag&& lag, Out&& out) {
  out.noalias() = input_weight * u;
  out.colwise() += input_bias;
  for (int j = 0; j < blocks; ++j) out += lag(j);
  RnnTanhInPlace(tanh, out);
}

}  // namespace ddpd
