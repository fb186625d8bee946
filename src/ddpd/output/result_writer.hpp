// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Writes a solve's results: result.json (summary, iterations, resolved config, history,
// trajectory, policy) and trajectory.csv, iterations.csv, feedforward.csv, gains.csv.
// Written atomically through output_directory.hpp.

#include <string>

#include "ddpd/config/problem_config.hpp"
#include "ddpd/output/output_directory.hpp"
#include "ddpd/solver/solver.hpp"

namespace ddpd::io {

struct SolveOutput {
  const ProblemConfig& config;
  const Problem& problem;
  const SolveSummary& summary;
  const Trajectory& trajectory;
  const Policy& policy;
  bool policy_matches_trajectory;
  std::string version;
};

// format: json | csv | both. Throws std::runtime_error on an I/O failure or a non-finite
// value (nothing is then left behind), OutputRefused (output_directory.hpp) if the target
// stopped being replaceable during the run.
WriteReport WriteSolveOutput(const SolveOutput& output, const std::string& directory,
                             const std::string& format);

}  // namespace ddpd::io
