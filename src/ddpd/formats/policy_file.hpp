// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Reads the policy of a `ddpd solve` result.json (nominal x, u and the gains K_j(i)) for
// `ddpd simulate`.

#include <map>
#include <string>

#include "ddpd/sim/closed_loop_policy.hpp"

namespace ddpd::io {

struct PolicyFile {
  ClosedLoopPolicy policy;
  int delay_steps = 0;  // k of the model the policy was solved on
  double dt = 0;
  double final_cost = 0;
  std::string status;
  std::string path;
  // "FILE:LINE:COLUMN" of problem.state_dim, control_dim, delay_steps, horizon and dt, for
  // errors found when the policy meets the plant.
  std::map<std::string, std::string> locations;
  std::string Where(const std::string& key) const {
    const auto at = locations.find(key);
    return at == locations.end() ? path : at->second;
  }
};

// Throws ConfigError naming the file (with line:column once parsed), the JSON key that is
// missing or malformed, and a repeated key anywhere in the file.
PolicyFile LoadPolicyFile(const std::string& path);
// The same checks on the file's text; source names it in the issues.
PolicyFile ParsePolicyText(const std::string& text, const std::string& source);

}  // namespace ddpd::io
