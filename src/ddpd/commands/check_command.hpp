// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// `ddpd check CONFIG [--points P] [--seed S] [--set key.path=value]... [--max-memory SIZE] [-q]`:
// the config's model and cost derivatives against central differences (model/derivative_check.hpp)
// at the rollout of the initial controls and at P random perturbations of it; a table of the worst
// relative error per block on stdout; exit 0 when every block is within the tolerance, 4 when not.

#include <cstdint>
#include <string>
#include <vector>

namespace ddpd::commands {

struct CheckCommandOptions {
  std::string config_path;
  std::vector<std::string> overrides;
  int points = 3;
  uint64_t seed = 0;
  double tolerance = 1e-6;
  bool quiet = false;      // no table, only the verdict line
  std::string max_memory;  // --max-memory: "" = limits.memory or the default budget
};

int RunCheck(const CheckCommandOptions& options);

}  // namespace ddpd::commands
