#pragma once
// Reads the policy of a `ddpd solve` result.json (nominal x, u and the gains K_j(i)) for
// `ddpd simulate`.

#include <string>

#include "ddpd/sim/closed_loop_policy.hpp"

namespace ddpd::io {

struct PolicyFile {
  ClosedLoopPolicy policy;
  int delay_steps = 0;  // k of the model the policy was solved on
  double dt = 0;
  double final_cost = 0;
  std::string status;
};

// Throws ConfigError naming the file and the JSON key that is missing or malformed.
PolicyFile LoadPolicyFile(const std::string& path);
// The same checks on the file's text; source names it in the issues.
PolicyFile ParsePolicyText(const std::string& text, const std::string& source);

}  // namespace ddpd::io
