#pragma once
// A solved policy as a controller for a plant (eq:forwardpassdelay with alpha = 0 around the
// solved trajectory):
//   u_i = ubar_i + sum_{j <= min(i, k_p)} K_j(i) (x^plant_{i-j} - xbar_{i-j})
// The policy may come from a model with another delay k_p than the plant's: gains exist for
// the k_p + 1 blocks the policy has. Deviations before time 0 are zero, as in the solver.

#include <functional>
#include <vector>

#include "ddpd/core/window.hpp"

namespace ddpd {

struct ClosedLoopPolicy {
  Matrix nominal_states;    // n x (N+1), times 0..N
  Matrix nominal_controls;  // m x N
  std::vector<Matrix> gains;  // N entries, m x n(k_p+1); block j multiplies x_{i-j} - xbar_{i-j}

  int state_dim() const { return static_cast<int>(nominal_states.rows()); }
  int control_dim() const { return static_cast<int>(nominal_controls.rows()); }
  int horizon() const { return static_cast<int>(nominal_controls.cols()); }
  int num_blocks() const { return gains.empty() ? 1 : static_cast<int>(gains[0].cols()) / state_dim(); }
};

// How the controller sees the plant. Identity (dim = 0): the plant's state is the policy's
// state. Otherwise map writes y = h(x_plant) for the policy's first `dim` states (a network's
// visible coordinates); only those gain columns act, the rest (hidden units) are dropped:
//   u_i = ubar_i + sum_j K_j(i)[:, 0:dim] (h(x^plant_{i-j}) - xbar_{i-j}[0:dim])
struct PlantObservation {
  int dim = 0;
  std::function<void(ConstVectorRef plant_state, VectorRef observed)> map;
};

// Which gains act: none (open loop), all, or the listed delay blocks x state components.
struct FeedbackSelection {
  enum class Mode { kNone, kAll, kSelected } mode = Mode::kAll;
  bool all_blocks = true;   // kSelected: every delay block, else only `blocks`
  bool all_states = true;   // kSelected: every state component, else only `states`
  std::vector<int> blocks;  // delay blocks j (0 = current time)
  std::vector<int> states;  // 0-based state components
};

// Zeroes every gain entry the selection does not keep.
void ApplyFeedbackSelection(const FeedbackSelection& selection, ClosedLoopPolicy& policy);

}  // namespace ddpd
