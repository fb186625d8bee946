// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// `ddpd simulate CONFIG --policy RESULT.json [-o DIR] [--set key.path=value]... [--no-timings]
// [-q|-v]`

#include <string>
#include <vector>

namespace ddpd::commands {

struct SimulateCommandOptions {
  std::string config_path;
  std::string policy_path;
  std::string output_directory;  // default: <output.directory>_simulate
  std::string max_memory;        // --max-memory: "" = limits.memory or the default budget
  std::vector<std::string> overrides;
  bool quiet = false;
  bool verbose = false;
  bool no_timings = false;  // --no-timings: output.timings false
};

int RunSimulate(const SimulateCommandOptions& options);

}  // namespace ddpd::commands
