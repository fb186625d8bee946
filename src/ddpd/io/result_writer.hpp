#pragma once
// Writes a solve's results: result.json (summary, iterations, resolved config, history,
// trajectory, policy) and trajectory.csv, iterations.csv, feedforward.csv, gains.csv.
//
// Output safety: everything is written into a hidden staging directory next to the target
// and renamed into place at the end, so a failed or interrupted run leaves the previous
// result (or nothing) and never a partial one. An existing target directory is replaced as a
// whole, but only if it holds nothing but files ddpd writes; otherwise the run is refused.

#include <string>

#include "ddpd/io/problem_config.hpp"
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

// "" if directory may receive results, else why not (checked before solving).
std::string CheckOutputDirectory(const std::string& directory);

// format: json | csv | both. Throws std::runtime_error on an I/O failure or a non-finite
// value (nothing is then left behind).
void WriteSolveOutput(const SolveOutput& output, const std::string& directory,
                      const std::string& format);

}  // namespace ddpd::io
