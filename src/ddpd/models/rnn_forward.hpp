// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The forward pass of the delayed recurrent network (eq:nn), one code path for the model
// (DelayedRnnDynamics: one state per call) and the trainer (train/rnn_trainer.cpp: a shard of
// sequences side by side as columns):
//   a_j(x)  = tanh(W_j x + b_j)                              lag activation of block j
//   x_{i+1} = tanh(W_u u_i + b_u + sum_{j=0}^{k} a_j(x_{i-j}))
// The model computes a_j(x_{i-j}) at each step; the trainer computes every block's activation
// of a state at once (the stacked W_0; ...; W_k) and reads block j of it k+1 steps later. The
// operations and their order per entry are the same, so for the same tanh the two agree to
// the bit in a build without FMA (tests/test_rnn_models.cpp; with DDPD_NATIVE, Eigen fuses
// multiply-adds in full vector registers only, and the two products split rows differently).
//
// The tanh is a choice: std::tanh (the model's default, what `ddpd solve` uses) or the
// trainer's RnnFastTanh (rnn_forward.cpp: a branch-free expm1 polynomial that the compiler
// vectorises; tanh dominated training's cost). The fast one is within kFastTanhMaxError of the
// true tanh, relative and so also absolute (|tanh| <= 1), about 4 ulp of 1, as std::tanh is
// within about 1 ulp: a network trained with it and solved with std::tanh is the same map to
// that accuracy, and the derivatives 1 - y^2 of both models are those of their forward map to
// that accuracy.

#include "ddpd/core/window.hpp"

namespace ddpd {

enum class RnnTanh {
  kStd,  // std::tanh (what Eigen's array tanh computes for doubles)
  kFast  // RnnFastTanh, vectorised; within kFastTanhMaxError of tanh
};

// Bound on |RnnFastTanh(x) - tanh(x)| / |tanh(x)| for every finite x (4.5 ulp of 1; the
// derivation is in rnn_forward.cpp, the dense-grid check in tests/test_rnn_models.cpp).
constexpr double kFastTanhMaxError = 1e-15;

// tanh(x) by RnnTanh::kFast (one entry; RnnTanhInPlace applies the same function).
double RnnFastTanh(double x);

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
