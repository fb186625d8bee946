// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Writes a `ddpd mpc` run, atomically: samples.csv (as simulate's: sample,i,t,x1..xn,u1..um of
// the plant), steps.csv (one row per re-solve:
// sample,i,horizon,solve_time_s,solve_cpu_s,iterations,status, predicted_cost) and summary.json
// (cost statistics, final-state error against the first plan, the angle from upright for a
// pendulum-like plant, divergence count, re-solve times and the real-time factor dt / p95).

#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "ddpd/output/output_directory.hpp"
#include "ddpd/sim/receding_horizon.hpp"

namespace ddpd::io {

struct MpcOutput {
  const Problem& plant;
  const RecedingHorizonResult& result;
  PlantObservation observation;  // dim > 0: the plan's states are observed coordinates (a network)
  // The plant's distance from upright in degrees (UprightPlant::UprightAngleErrorDeg); empty: none.
  std::function<std::optional<double>(ConstVectorRef)> upright_error_deg;
  bool timings = true;   // false: solve times are empty cells / null
  nlohmann::json extra;  // merged into summary.json (config, seed, output directory, ...)
  // With constraints: ClosedLoopViolations of every sample's closed loop and the tolerance
  // (samples.csv's violation column, summary.json's constraint_violation); else empty.
  std::vector<Vector> constraint_violations = {};
  double constraint_tolerance = 0;
};

nlohmann::json MpcSummary(const MpcOutput& output);
WriteReport WriteMpcOutput(const MpcOutput& output, const std::string& directory);

}  // namespace ddpd::io
