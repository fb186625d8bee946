// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// `ddpd solve CONFIG [-o DIR] [--set key.path=value]... [--format json|csv|both] [--no-timings]
// [-q|-v]`

#include <string>
#include <vector>

namespace ddpd::commands {

struct SolveCommandOptions {
  std::string config_path;
  std::string output_directory;  // overrides output.directory
  std::string max_memory;        // --max-memory: "" = limits.memory or the default budget
  std::vector<std::string> overrides;
  std::string format;  // overrides output.format
  bool quiet = false;
  bool verbose = false;
  bool no_timings = false;  // --no-timings: output.timings false
};

int RunSolve(const SolveCommandOptions& options);

}  // namespace ddpd::commands
