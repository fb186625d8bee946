// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Writes a solve's results: result.json (summary, iterations, resolved config, history,
// trajectory, policy) and trajectory.csv, iterations.csv, feedforward.csv, gains.csv, and with
// constraints their values and multipliers along the trajectory (constraints.csv and result.json's
// "constraints").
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
  // Solver::constraints(): with Problem::constraints, g and the multipliers at trajectory (null
  // without constraints, or when the solver gave none).
  const ConstraintTable* constraints = nullptr;
};

// Whether constraint c is active at step i where it is imposed (docs/outputs.md,
// "constraints.csv"): an equality always, an inequality when g >= -tolerance (on its bound or
// beyond it). Not imposed: false.
bool ConstraintActive(const Problem& problem, const ConstraintTable& table, double tolerance, int i,
                      int c);
int CountActiveConstraints(const Problem& problem, const ConstraintTable& table, double tolerance);

// format: json | csv | both. Throws std::runtime_error on an I/O failure or a non-finite
// value (nothing is then left behind), OutputRefused (output_directory.hpp) if the target
// stopped being replaceable during the run.
WriteReport WriteSolveOutput(const SolveOutput& output, const std::string& directory,
                             const std::string& format);

}  // namespace ddpd::io
