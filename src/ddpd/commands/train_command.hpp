// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// `ddpd train CONFIG [-o WEIGHTS.json] [--set key.path=value]... [--no-timings] [-q|-v]`: generates
// the pendulum data set, trains the delayed recurrent network and writes its weights file
// (atomically), with a "training" record of how it was made.

#include <string>
#include <vector>

namespace ddpd::commands {

struct TrainCommandOptions {
  std::string config_path;
  std::string weights_path;  // overrides output.weights
  std::string max_memory;    // --max-memory: "" = limits.memory or the default budget
  std::vector<std::string> overrides;
  bool quiet = false;
  bool verbose = false;
  bool no_timings = false;  // --no-timings: output.timings false
};

int RunTrain(const TrainCommandOptions& options);

}  // namespace ddpd::commands
