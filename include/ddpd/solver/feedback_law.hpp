// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The one feedback law of a delayed policy, used by the solver's forward pass (rollout.cpp,
// eq:forwardpassdelay) and by running a solved policy on a plant (sim/monte_carlo.cpp):
//   u_i += sum_{j=0}^{min(i, B-1)} K_j(i)[:, 0:dim] (y_{i-j} - ybar_{i-j})
// K_j(i) is column block j (n_p columns) of the m x n_p B gain matrix; y is what the
// controller sees of the state at time i-j (the state itself, dim = n_p, or an observation of
// a plant's state, dim <= n_p: the first dim states of the policy are the observed ones, and
// the gains of the others, e.g. a network's hidden units, do not act). Deviations before time
// 0 are zero (the history is given), so those blocks are skipped. A gain selection
// (sim/closed_loop_policy.hpp, FeedbackSelection) is applied to the gains beforehand.
//
// deviation(t) returns y_t - ybar_t (dim entries), typically a workspace vector it fills: the
// law allocates nothing.
//
// With dead time on a control the state is (x, p), p the carried past controls
// (model/delayed_dynamics.hpp, ControlHistory): the columns of p in block j are the gains on
// u_{i-1-j} - ubar_{i-1-j}, applied by the same sum. A policy file keeps them as their own
// blocks and its reader puts them back in these columns (formats/policy_file.hpp).

#include <algorithm>

#include "ddpd/core/window.hpp"

namespace ddpd {

struct FeedbackShape {
  int policy_state_dim = 0;  // n_p: columns per gain block
  int blocks = 1;            // B = k_p + 1
  int dim = 0;               // acting columns of each block (dim <= n_p)
};

template <typename Deviation>
void AddFeedback(const Matrix& gain, int i, const FeedbackShape& shape, Deviation&& deviation,
                 VectorRef control) {
  for (int j = 0; j <= std::min(i, shape.blocks - 1); ++j) {
    const auto& delta = deviation(i - j);
    // lazyProduct: an m x n product is too short for GEMV's set-up to pay.
    control.noalias() +=
        gain.block(0, j * shape.policy_state_dim, gain.rows(), shape.dim).lazyProduct(delta);
  }
}

}  // namespace ddpd
