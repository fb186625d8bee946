// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/models/rnn_weights.hpp"

#include <sstream>

namespace ddpd {

std::string RnnWeights::Validate() const {
  std::ostringstream why;
  const int n = state_dim, m = control_dim, blocks = delay_steps + 1;
  if (delay_steps < 0) why << "delay_steps must be >= 0; ";
  if (n < 1 || m < 1) why << "state_dim and control_dim must be >= 1; ";
  if (visible_dim < 1 || visible_dim > n) why << "visible_dim must be in 1..state_dim; ";
  if (static_cast<int>(lag_weights.size()) != blocks ||
      static_cast<int>(lag_biases.size()) != blocks)
    why << "need k+1 = " << blocks << " lag weights and biases; ";
  for (size_t j = 0; j < lag_weights.size(); ++j)
    if (lag_weights[j].rows() != n || lag_weights[j].cols() != n || !lag_weights[j].allFinite())
      why << "W_" << j << " must be a finite " << n << " x " << n << " matrix; ";
  for (size_t j = 0; j < lag_biases.size(); ++j)
    if (lag_biases[j].size() != n || !lag_biases[j].allFinite())
      why << "b_" << j << " must be " << n << " finite numbers; ";
  if (input_weight.rows() != n || input_weight.cols() != m || !input_weight.allFinite())
    why << "W_u must be a finite " << n << " x " << m << " matrix; ";
  if (input_bias.size() != n || !input_bias.allFinite())
    why << "b_u must be " << n << " finite numbers; ";
  return why.str();
}

}  // namespace ddpd
