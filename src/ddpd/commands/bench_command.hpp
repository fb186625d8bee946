// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// `ddpd bench CONFIG [--repeat R] [--set key.path=value]... [--csv FILE]`: times solves of one
// problem and reports medians of the solve and of each phase per iteration.

#include <string>
#include <vector>

namespace ddpd::commands {

struct BenchCommandOptions {
  std::string config_path;
  int repeat = 5;
  std::string max_memory;  // --max-memory: "" = limits.memory or the default budget
  std::vector<std::string> overrides;
  std::string csv_path;
};

int RunBench(const BenchCommandOptions& options);

}  // namespace ddpd::commands
