// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Parameters of the delayed recurrent network of the paper (eq:nn):
//   x_{i+1} = tanh(W_u u_i + b_u + sum_{j=0}^{k} tanh(W_j x_{i-j} + b_j))
// over the augmented state x = [visible; hidden] (n = visible_dim + hidden units). Training
// scores the visible part only. Stored on disk as JSON (see formats/rnn_weights_file.hpp).

#include <string>
#include <vector>

#include "ddpd/core/window.hpp"

namespace ddpd {

struct RnnWeights {
  int delay_steps = 0;  // k
  int state_dim = 0;    // n, visible + hidden
  int visible_dim = 0;
  int control_dim = 0;              // m
  std::vector<Matrix> lag_weights;  // W_0..W_k, each n x n
  std::vector<Vector> lag_biases;   // b_0..b_k, each n
  Matrix input_weight;              // W_u, n x m
  Vector input_bias;                // b_u, n

  // Empty when every shape matches the sizes and every value is finite; else what is wrong.
  std::string Validate() const;
};

}  // namespace ddpd
