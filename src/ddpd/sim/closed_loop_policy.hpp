// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// A solved policy as a controller for a plant (eq:forwardpassdelay with alpha = 0 around the
// solved trajectory):
//   u_i = ubar_i + sum_{j <= min(i, k_p)} K_j(i) (x^plant_{i-j} - xbar_{i-j})
// The policy may come from a model with another delay k_p than the plant's: gains exist for
// the k_p + 1 blocks the policy has. Deviations before time 0 are zero, as in the solver.

#include <memory>
#include <string>
#include <vector>

#include "ddpd/core/window.hpp"
#include "ddpd/model/problem.hpp"
#include "ddpd/plants/observation.hpp"
#include "ddpd/sim/network_observer_settings.hpp"

namespace ddpd {

struct ClosedLoopPolicy {
  Matrix nominal_states;      // n x (N+1), times 0..N
  Matrix nominal_controls;    // m x N
  std::vector<Matrix> gains;  // N entries, m x n(k_p+1); block j multiplies x_{i-j} - xbar_{i-j}

  int state_dim() const { return static_cast<int>(nominal_states.rows()); }
  int control_dim() const { return static_cast<int>(nominal_controls.rows()); }
  int horizon() const { return static_cast<int>(nominal_controls.cols()); }
  int num_blocks() const {
    return gains.empty() ? 1 : static_cast<int>(gains[0].cols()) / state_dim();
  }
};

// How the controller sees the plant. Identity (no map, dim() = 0): the plant's state is the
// policy's state. Otherwise map (plants/observation.hpp) gives y = h(x_plant) for the policy's
// first dim() states (a network's visible coordinates); only those gain columns act, the rest
// (hidden units) are dropped (the law is solver/feedback_law.hpp):
//   u_i = ubar_i + sum_j K_j(i)[:, 0:dim] (h(x^plant_{i-j}) - xbar_{i-j}[0:dim])
//
// With a network as well (simulation.observer: network, sim/network_observer.hpp), the
// controller keeps a running estimate z of the network's full state from the applied controls
// and the measured observations, and the gains of every state, hidden units included, act:
//   u_i = ubar_i + sum_j K_j(i) (z_{i-j} - xbar_{i-j})
struct PlantObservation {
  std::shared_ptr<const Observation> map;
  std::shared_ptr<const DelayedDynamics> network;  // null: no observer
  Matrix network_history;  // the network's initial window (n_p x (k_p+1), newest first)
  NetworkObserverSettings observer_settings;  // how the observer corrects its estimate
  // The network's dt: the observer evaluates it on the window of step i at t = i dt, the time
  // the plant is at (0: at t = 0 throughout, for a network that does not read t).
  double network_time_step = 0;
  int dim() const { return map ? map->dim() : 0; }
  bool observer() const { return map && network; }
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

// One reason why a policy cannot drive a plant. field names the policy's property (as the keys
// of a result.json: "problem.state_dim", "problem.control_dim", "problem.horizon") or the
// selection's ("simulation.feedback.blocks"), or "observation"; expected and found are phrases
// for a message "field: expected ..., found ...".
struct PolicyFitIssue {
  std::string field, expected, found;
};

// Whether policy can run on plant through observation with the selection: same m; the plant's
// n unless an observation maps the plant's n states to the policy's first dim() <= n_p; a
// horizon at least the plant's; selected delay blocks that the policy has. Empty: it fits.
std::vector<PolicyFitIssue> PolicyFitIssues(const Problem& plant, const ClosedLoopPolicy& policy,
                                            const PlantObservation& observation = {},
                                            const FeedbackSelection& selection = {});
// The same as one message, one "field: expected ..., found ..." line per issue ("" if it fits).
std::string CheckPolicyFitsPlant(const Problem& plant, const ClosedLoopPolicy& policy,
                                 const PlantObservation& observation = {},
                                 const FeedbackSelection& selection = {});

}  // namespace ddpd
