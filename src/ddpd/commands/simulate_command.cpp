#include "ddpd/commands/simulate_command.hpp"

#include <spdlog/spdlog.h>

#include <chrono>

#include "ddpd/commands/config_loading.hpp"
#include "ddpd/config/memory_estimate.hpp"
#include "ddpd/output/output_directory.hpp"
#include "ddpd/formats/policy_file.hpp"
#include "ddpd/config/registry/problem_builder.hpp"
#include "ddpd/output/simulation_writer.hpp"
#include "ddpd/commands/exit_codes.hpp"
#include "ddpd/commands/interrupt_notice.hpp"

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
  if (const std::string why = io::CheckOutputDirectory(directory, inputs); !why.empty()) {
    spdlog::error("output: {}", why);
    return kExitInvalidInput;
  }
  ClosedLoopPolicy& policy = policy_file.policy;
  // A policy solved on a network drives its plant through the plant's observation: the
  // network's visible states are what the plant shows of itself (the pendulum: scale (sin, -cos)
  // of theta).
  PlantObservation observation;
  const io::ModelConfig& plant_model = config.simulation.has_plant ? config.simulation.plant_model : config.model;
  // A network's own map (the one its training data went through) before the plant's default.
  const auto network_observation = config.model.spec->VisibleObservation();
  const auto plant_observation = network_observation && network_observation->plant_state_dim() == plant.state_dim()
                                      ? network_observation
                                      : plant_model.spec->PlantObservation();
  if (policy.state_dim() != plant.state_dim() && plant_observation && policy.state_dim() >= plant_observation->dim()) {
    observation.map = plant_observation;
    if (!o.quiet)
      spdlog::info("policy has n = {}, the {} plant n = {}: feedback on its {} observation against the policy's "
                   "first {} (visible) states{}",
                   policy.state_dim(), plant_model.type, plant.state_dim(), plant_observation->name(),
                   observation.dim(),
                   config.simulation.network_observer ? "" : "; hidden-state gains dropped");
  }
  if (config.simulation.network_observer) {
    // The observer runs the problem's model (the network the policy was solved on) from the
    // problem's initial window, and every gain acts on observer - nominal.
    if (!observation.map) {
      ReportConfigError(io::ConfigError({{config.Where("simulation.observer"), "simulation.observer",
                                          "expected none: an observer needs a policy solved on a network "
                                          "(n = " + std::to_string(policy.state_dim()) +
                                              ") driving a plant seen through an observation (the " +
                                              plant_model.type + " plant has n = " +
                                              std::to_string(plant.state_dim()) + ")"}}),
                        o.config_path);
      return kExitInvalidInput;
    }
    const Problem network = io::BuildProblem(config);
    if (network.state_dim() != policy.state_dim()) {
      ReportConfigError(io::ConfigError({{config.Where("simulation.observer"), "simulation.observer",
                                          "expected the config's model to be the policy's network (n = " +
                                              std::to_string(policy.state_dim()) + "), found n = " +
                                              std::to_string(network.state_dim()) + " (model at " +
                                              config.Where("model") + ")"}}),
                        o.config_path);
      return kExitInvalidInput;
    }
    observation.network = network.dynamics;
    observation.network_history = network.initial_history;
    observation.observer_settings = config.simulation.observer_settings;
    const bool kalman = observation.observer_settings.correction == ObserverCorrection::kKalman;
    if (!o.quiet)
      spdlog::info("observer: {} (the config's model, {}); the gains of all {} states act on observer - nominal",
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
  if (std::abs(policy_file.dt - plant.time_step) > 1e-12 * plant.time_step)
    spdlog::warn("policy was solved with dt = {}, the plant steps with dt = {}", policy_file.dt, plant.time_step);
  ApplyFeedbackSelection(sim.feedback, policy);
  if (o.verbose) spdlog::info("resolved config: {}", io::ToJson(config).dump());

  if (const int code = CheckMemoryOrReport([&] { return io::EstimateSimulateMemory(config, plant, policy.num_blocks()); }, o.max_memory, config.memory_limit,
                                           o.config_path);
      code != kExitSuccess)
    return code;
  SimulationOptions options;
  options.samples = sim.samples;
  options.seed = sim.seed;
  options.noise_sigma = sim.noise;
  options.divergence_bound = sim.divergence_bound;
  options.threads = sim.threads;
  if (sim.saturate && config.control_bounds.active()) {
    if (config.control_bounds.lower.size() != plant.control_dim()) {
      ReportConfigError(io::ConfigError({{config.Where("constraints.control"), "constraints.control",
                                          "expected bounds for the plant's m = " +
                                              std::to_string(plant.control_dim()) + " controls"}}),
                        o.config_path);
      return kExitInvalidInput;
    }
    options.saturation = config.control_bounds;
  }
  const auto start = std::chrono::steady_clock::now();
  const auto samples = SimulatePolicy(plant, policy, options, observation);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  nlohmann::json extra = {{"policy", {{"file", o.policy_path}, {"delay_steps", policy_file.delay_steps},
                                       {"solved_cost", policy_file.final_cost}, {"status", policy_file.status}}},
                          {"plant", {{"delay_steps", plant.num_delays()}, {"dt", plant.time_step}}},
                          {"horizon", plant.horizon},
                          {"seed", sim.seed},
                          {"output", {{"directory", directory}}},  // -o or <output.directory>_simulate
                          {"config", io::ToJson(config)}};
  if (config.control_bounds.active()) extra["saturate"] = options.saturation.active();
  io::SimulationOutput output{plant, policy, samples, io::ToJson(sim.feedback), sim.noise, extra, observation};
  const nlohmann::json summary = io::SimulationSummary(output);
  if (const int written = WriteAndReport(directory, [&] { return io::WriteSimulationOutput(output, directory); });
      written != kExitSuccess)
    return written;
  if (!o.quiet) {
    const auto& cost = summary["cost"];
    spdlog::info("{} samples ({} diverged) in {:.3f} s; cost mean {} (median {}), final-state error mean {}",
                 samples.size(), summary["diverged"].get<int>(), seconds, cost["mean"].dump(),
                 cost["median"].dump(), summary["final_state_error"]["mean"].dump());
    spdlog::info("wrote {}/ (samples.csv, stats.csv, summary.json)", directory);
  }
  return kExitSuccess;
}

}  // namespace ddpd::commands
