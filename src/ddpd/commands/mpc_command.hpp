// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// `ddpd mpc CONFIG [-o DIR] [--set key.path=value]... [--no-timings] [-q|-v]`: receding-horizon
// control of the config's plant (mpc.plant, default the problem's own model) by re-solving the
// problem from the measured window (sim/receding_horizon.hpp), Monte Carlo over noise.

#include <string>
#include <vector>

namespace ddpd::commands {

struct MpcCommandOptions {
  std::string config_path;
  std::string output_directory;  // default: <output.directory>_mpc
  std::string max_memory;        // --max-memory: "" = limits.memory or the default budget
  std::vector<std::string> overrides;
  bool quiet = false;
  bool verbose = false;
  bool no_timings = false;  // --no-timings: solve times written as empty cells / null
};

int RunMpc(const MpcCommandOptions& options);

}  // namespace ddpd::commands
