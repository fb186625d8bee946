// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Writes a simulate run: samples.csv (long: sample,i,t,x1..xn,u1..um), stats.csv (per step:
// the policy's nominal state, and mean, standard deviation and standard error of every state
// over the samples that did not diverge) and summary.json (costs, divergence count,
// final-state error), atomically.

#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "ddpd/output/output_directory.hpp"
#include "ddpd/sim/monte_carlo.hpp"

namespace ddpd::io {

struct SimulationOutput {
  const Problem& plant;
  const ClosedLoopPolicy& policy;
  const std::vector<SampleOutcome>& samples;
  nlohmann::json feedback;  // the selection, as in the resolved config
  double noise = 0;
  nlohmann::json extra;               // merged into summary.json (policy path, seed, config, ...)
  PlantObservation observation = {};  // dim > 0: the policy's states are observed coordinates
  // With constraints: ClosedLoopViolations (sim/closed_loop_constraints.hpp) of every sample, and
  // the tolerance a sample is judged by; empty without constraints (the files keep their bytes).
  std::vector<Vector> constraint_violations = {};
  double constraint_tolerance = 0;
};

// samples.csv: sample,i,t,x1..xn,u1..um for count samples (at(s) is sample s), every step a
// sample completed; a diverged sample's non-finite last state, a non-finite control and missing
// controls are empty cells (no NaN or infinity is ever written). violations non-null: a last
// column `violation`, the sample's largest hard-constraint violation at the step (empty for a
// diverged sample).
std::string SamplesCsv(const Problem& plant, size_t count,
                       const std::function<const SampleOutcome&(size_t)>& at,
                       const std::vector<Vector>* violations = nullptr);

// summary.json's "constraint_violation" of a closed loop with constraints: over the samples that
// did not diverge, the mean, std and max of each sample's largest violation, how many exceed
// tolerance, and the per-sample values (null: diverged).
nlohmann::json ConstraintViolationSummary(const std::vector<Vector>& violations, double tolerance);

nlohmann::json SimulationSummary(const SimulationOutput& output);
WriteReport WriteSimulationOutput(const SimulationOutput& output, const std::string& directory);

}  // namespace ddpd::io
