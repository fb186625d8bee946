// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Reads the policy of a `ddpd solve` result.json (nominal x, u and the gains K_j(i)) for
// `ddpd simulate`, and the fingerprint of the model it was solved for (policy.model), which
// `ddpd solve` records and `ddpd simulate` compares with the config's problem model.

#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "ddpd/config/registry/model_registry.hpp"
#include "ddpd/sim/closed_loop_policy.hpp"

namespace ddpd::io {

// The policy's layout in result.json. Version 1 (a file without policy.version): gains[i][j]
// over the model's states. Version 2, written for a model that carries past controls in its
// state (ControlHistory): also past_control_gains[i][j] (m rows, one number per carried control:
// the gain on u_{i-1-j}[c]) and past_controls {controls (0-based), names, longest_lag,
// last_before_start (u_{-1}[c])}; problem.state_dim and trajectory.x are the model's states.
// The reader reassembles the full gain over (x, p) and the nominal p (p_0 = u_{-1}, then
// p_t = ubar_{t-1}), so ClosedLoopPolicy is the solver's policy, bit for bit.
inline constexpr int kPolicyFormatVersion = 2;

struct PolicyFile {
  ClosedLoopPolicy policy;
  int delay_steps = 0;  // k of the model the policy was solved on
  int version = 1;      // policy.version (1: none in the file)
  // The carried past controls (0-based; empty in version 1): policy.state_dim() is the model's
  // states plus one per entry.
  std::vector<int> past_controls;
  double dt = 0;
  double final_cost = 0;
  std::string status;
  std::string path;
  // policy.model: the model the policy was solved for (ModelFingerprint); null in a file
  // written before ddpd recorded it.
  nlohmann::json model;
  // "FILE:LINE:COLUMN" of problem.state_dim, control_dim, delay_steps, horizon and dt, for
  // errors found when the policy meets the plant.
  std::map<std::string, std::string> locations;
  std::string Where(const std::string& key) const {
    const auto at = locations.find(key);
    return at == locations.end() ? path : at->second;
  }
};

// The problem model as policy.model records it: the resolved model section (as result.json's
// config.model writes it) with delay_steps (and a network's sizes and observation, from
// ModelDerivedJson) and without what does not define the dynamics (delay in seconds, which
// is delay_steps dt; derived active blocks; a network's recorded plant), a network's weights
// path replaced by its content: weights_digest, a 64-bit FNV-1a digest of the sizes and the
// bits of every weight. Canonical: the same model gives the same bytes, whatever file holds it.
nlohmann::json ModelFingerprint(const ModelConfig& model);

// One difference between two fingerprints: "parameter k = 2" in the policy's, "k = 3" in the
// config's (a missing entry is "(none)").
struct ModelDifference {
  std::string policy;  // e.g. "parameter k = 2"
  std::string config;  // e.g. "k = 3"
};
// Every difference, in key order (only the type when the types differ; the equations are left
// out when the state names differ); empty when the models are the same.
std::vector<ModelDifference> ModelDifferences(const nlohmann::json& policy_model,
                                              const nlohmann::json& config_model);

// Throws ConfigError naming the file (with line:column once parsed), the JSON key that is
// missing or malformed, and a repeated key anywhere in the file.
PolicyFile LoadPolicyFile(const std::string& path);
// The same checks on the file's text; source names it in the issues.
PolicyFile ParsePolicyText(const std::string& text, const std::string& source);

}  // namespace ddpd::io
