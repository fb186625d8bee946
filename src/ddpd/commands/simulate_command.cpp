// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/commands/simulate_command.hpp"

#include <spdlog/spdlog.h>

#include <chrono>

#include "ddpd/commands/config_loading.hpp"
#include "ddpd/commands/exit_codes.hpp"
#include "ddpd/commands/interrupt_notice.hpp"
#include "ddpd/config/memory_estimate.hpp"
#include "ddpd/config/registry/problem_builder.hpp"
#include "ddpd/formats/policy_file.hpp"
#include "ddpd/output/output_directory.hpp"
#include "ddpd/output/simulation_writer.hpp"
#include "ddpd/sim/closed_loop_constraints.hpp"
#include "ddpd/sim/plant_fit.hpp"

namespace ddpd::commands {

int RunSimulate(const SimulateCommandOptions& o) {
  io::ProblemConfig config;
  io::PolicyFile policy_file;
  Problem plant;
  try {
    config = LoadConfigOrThrow(o.config_path, o.overrides);
    policy_file = io::LoadPolicyFile(o.policy_path);
    plant = io::BuildPlant(config);
  } catch (const io::ConfigError& e) {
    ReportConfigError(e, o.config_path);
    return kExitInvalidInput;
  }
  if (o.no_timings) config.output.timings = false;
  const std::string directory =
      o.output_directory.empty() ? config.output.directory + "_simulate" : o.output_directory;
  auto inputs = io::InputFiles(config);
  inputs.emplace_back("policy", o.policy_path);
  if (const int code = CheckOutputDirectoryOrReport(directory, inputs); code != kExitSuccess)
    return code;
  ClosedLoopPolicy& policy = policy_file.policy;
  // A policy solved on a network drives its plant through the plant's observation: the
  // network's visible states are what the plant shows of itself (the pendulum: scale (sin, -cos)
  // of theta).
  PlantObservation observation;
  const io::ModelConfig& plant_model =
      config.simulation.has_plant ? config.simulation.plant_model : config.model;
  observation.map = PolicyObservationMap(policy.state_dim(), plant.state_dim(),
                                         io::VisibleObservation(config.model),
                                         io::BuiltinObservation(plant_model));
  if (observation.map && !o.quiet)
    spdlog::info(
        "policy has n = {}, the {} plant n = {}: feedback on its {} observation against the "
        "policy's "
        "first {} (visible) states{}",
        policy.state_dim(), plant_model.type, plant.state_dim(), observation.map->name(),
        observation.dim(),
        config.simulation.network_observer ? "" : "; hidden-state gains dropped");
  const auto report = [&](const std::string& key, const std::string& why) {
    ReportConfigError(io::ConfigError({{config.Where(key), key, why}}), o.config_path);
    return kExitInvalidInput;
  };
  if (config.simulation.network_observer) {
    // The observer runs the problem's model (the network the policy was solved on) from the
    // problem's initial window, and every gain acts on observer - nominal.
    if (const std::string why = ObserverWithoutObservationIssue(policy.state_dim(), observation,
                                                                plant, plant_model.type);
        !why.empty())
      return report("simulation.observer", why);
    const Problem network = io::BuildProblem(config);
    if (const std::string why =
            ObserverNetworkIssue(policy.state_dim(), network, "model at " + config.Where("model"));
        !why.empty())
      return report("simulation.observer", why);
    observation.network = network.dynamics;
    observation.network_history = network.initial_history;
    observation.network_time_step = network.time_step;
    observation.observer_settings = config.simulation.observer_settings;
    const bool kalman = observation.observer_settings.correction == ObserverCorrection::kKalman;
    if (!o.quiet)
      spdlog::info(
          "observer: {} (the config's model, {}); the gains of all {} states act on observer - "
          "nominal",
          kalman ? "kalman" : "network",
          kalman ? "corrected by a Kalman filter on its window"
                 : "its visible states replaced by the measurement",
          policy.state_dim());
  }
  // The policy against the plant: each mismatch names the policy's key at its line and the
  // config key it must fit at its line.
  const auto& sim = config.simulation;
  const std::string plant_key = config.simulation.has_plant ? "simulation.plant.model" : "model";
  const std::string plant_at = plant_key + " at " + config.Where(plant_key);
  // One check (sim/closed_loop_policy.hpp); here each issue gets the line of the key at fault
  // and of the config key it must fit.
  std::vector<io::ConfigIssue> issues;
  for (const PolicyFitIssue& issue : PolicyFitIssues(plant, policy, observation, sim.feedback)) {
    std::string location = policy_file.Where(issue.field), context;
    if (issue.field == "problem.state_dim" || issue.field == "problem.control_dim") {
      context = plant_at;
    } else if (issue.field == "problem.horizon") {
      context = "horizon at " + config.Where("horizon");
    } else if (issue.field == "simulation.feedback.blocks") {
      // The config reader cannot bound the blocks (the policy's k may differ from the config's).
      location = config.Where(issue.field);
      context = "problem.delay_steps at " + policy_file.Where("problem.delay_steps");
    } else {
      location = config.Where(plant_key);
    }
    // The context joins a closing parenthesis of the expected phrase, or opens its own.
    std::string expected = issue.expected;
    if (!context.empty() && !expected.empty() && expected.back() == ')')
      expected.insert(expected.size() - 1, ", " + context);
    else if (!context.empty())
      expected += " (" + context + ")";
    issues.push_back({location, issue.field, "expected " + expected + ", found " + issue.found});
  }
  if (!issues.empty()) {
    ReportConfigError(io::ConfigError(issues), o.config_path);
    return kExitInvalidInput;
  }
  // The policy belongs to the config's problem model (the plant may differ: simulation.plant).
  if (policy_file.model.is_null()) {
    spdlog::warn(
        "policy {} records no model (written by an older ddpd): it cannot be checked to be "
        "solved for the config's model",
        o.policy_path);
  } else {
    for (const io::ModelDifference& d :
         io::ModelDifferences(policy_file.model, io::ModelFingerprint(config.model)))
      issues.push_back({policy_file.Where("policy.model"), "policy.model",
                        "policy " + o.policy_path + " was solved for a model with " + d.policy +
                            ", the config's model (at " + config.Where("model") + ") has " +
                            d.config});
    if (!issues.empty()) {
      ReportConfigError(io::ConfigError(issues), o.config_path);
      return kExitInvalidInput;
    }
  }
  if (std::abs(policy_file.dt - plant.time_step) > 1e-12 * plant.time_step)
    spdlog::warn("policy was solved with dt = {}, the plant steps with dt = {}", policy_file.dt,
                 plant.time_step);
  ApplyFeedbackSelection(sim.feedback, policy);
  if (o.verbose) spdlog::info("resolved config: {}", io::ToJson(config).dump());

  if (const int code = CheckMemoryOrReport(
          [&] { return io::EstimateSimulateMemory(config, plant, policy.num_blocks()); },
          o.max_memory, config.memory_limit, o.config_path);
      code != kExitSuccess)
    return code;
  SimulationOptions options = sim.monte_carlo;
  if (sim.saturate && config.control_bounds.active()) {
    if (const std::string why = SaturationIssue(config.control_bounds, plant); !why.empty())
      return report("constraints.control", why);
    options.saturation = config.control_bounds;
  }
  const auto start = std::chrono::steady_clock::now();
  const auto samples = SimulatePolicy(plant, policy, options, observation);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  nlohmann::json extra = {
      {"policy",
       {{"file", o.policy_path},
        {"delay_steps", policy_file.delay_steps},
        {"solved_cost", policy_file.final_cost},
        {"status", policy_file.status}}},
      {"plant", {{"delay_steps", plant.num_delays()}, {"dt", plant.time_step}}},
      {"horizon", plant.horizon},
      {"seed", options.seed},
      {"output", {{"directory", directory}}},  // -o or <output.directory>_simulate
      {"config", io::ToJson(config, directory)}};
  if (config.control_bounds.active()) extra["saturate"] = options.saturation.active();
  io::SimulationOutput output{
      plant, policy, samples, io::ToJson(sim.feedback), options.noise_sigma, extra, observation};
  // The problem's constraints on each sample: they read the problem's state window, which is the
  // plant's states unless the policy sees the plant through an observation map.
  const bool judged = config.constraints.any() && observation.dim() == 0;
  if (judged) {
    const Problem problem = io::BuildProblem(config);
    if (problem.state_dim() == plant.state_dim() && problem.control_dim() == plant.control_dim()) {
      std::vector<const SampleOutcome*> runs;
      for (const SampleOutcome& sample : samples) runs.push_back(&sample);
      output.constraint_violations = ClosedLoopViolations(problem, runs);
      output.constraint_tolerance = config.solver.constraints.tolerance;
    }
  }
  const nlohmann::json summary = io::SimulationSummary(output);
  if (const int written =
          WriteAndReport(directory, [&] { return io::WriteSimulationOutput(output, directory); });
      written != kExitSuccess)
    return written;
  if (!o.quiet) {
    const auto& cost = summary["cost"];
    spdlog::info(
        "{} samples ({} diverged) in {:.3f} s; cost mean {} (median {}), final-state error mean {}",
        samples.size(), summary["diverged"].get<int>(), seconds, cost["mean"].dump(),
        cost["median"].dump(), summary["final_state_error"]["mean"].dump());
    if (summary.contains("constraint_violation")) {
      const auto& v = summary["constraint_violation"];
      spdlog::info(
          "constraints: largest violation per sample mean {}, max {} ({} of {} samples "
          "above the tolerance {})",
          v["mean"].dump(), v["max"].dump(), v["violated_samples"].get<int>(), samples.size(),
          output.constraint_tolerance);
    }
    spdlog::info("wrote {}/ (samples.csv, stats.csv, summary.json)", directory);
  }
  return kExitSuccess;
}

}  // namespace ddpd::commands
