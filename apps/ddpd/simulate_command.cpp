#include "simulate_command.hpp"

#include <spdlog/spdlog.h>

#include <chrono>

#include "config_loading.hpp"
#include "ddpd/io/memory_estimate.hpp"
#include "ddpd/io/output_directory.hpp"
#include "ddpd/io/policy_file.hpp"
#include "ddpd/io/problem_builder.hpp"
#include "ddpd/io/simulation_writer.hpp"
#include "exit_codes.hpp"

namespace ddpd::app {

void AddSimulateCommand(CLI::App& app, SimulateCommandOptions& o) {
  CLI::App* sim = app.add_subcommand(
      "simulate", "Run a solved policy on a plant (the config's simulation: section), with noise");
  sim->add_option("config", o.config_path, "YAML problem spec with a simulation: section")->required();
  sim->add_option("--policy", o.policy_path, "result.json written by ddpd solve")->required();
  sim->add_option("-o,--output", o.output_directory, "Output directory (default <output.directory>_simulate)");
  sim->add_option("--set", o.overrides, "Override a config key (repeatable)")->type_name("KEY.PATH=VALUE");
  // simulate writes no wall-clock field; the flag (recorded as output.timings in summary.json)
  // is accepted so that one set of options serves solve, simulate and train.
  sim->add_flag("--no-timings", o.no_timings, "Write no wall-clock fields (simulate writes none; as for solve)");
  sim->add_flag("-q,--quiet", o.quiet, "Errors only");
  sim->add_flag("-v,--verbose", o.verbose, "Also print the resolved config");
  sim->add_option("--max-memory", o.max_memory, "Refuse a run estimated to need more memory (e.g. 8G; default: half of the machine's)");
  sim->callback([&o] { throw CLI::RuntimeError(RunSimulate(o)); });
}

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
  // A policy solved on a network drives the true pendulum through its observation map: the
  // network's visible states are the plant's (scaled sin, -cos) of theta.
  PlantObservation observation;
  const io::ModelConfig& plant_model = config.simulation.has_plant ? config.simulation.plant_model : config.model;
  if (policy.state_dim() != plant.state_dim() && plant_model.type == "pendulum" && policy.state_dim() >= 2) {
    const PendulumParameters parameters = plant_model.pendulum;
    observation.dim = 2;
    observation.map = [parameters](ConstVectorRef x, VectorRef y) { y = PendulumObservation(parameters, x[0]); };
    if (!o.quiet)
      spdlog::info("policy has n = {}, the pendulum plant n = 2: feedback on the observed (scale sin, -cos) "
                   "of theta against the policy's first 2 (visible) states; hidden-state gains dropped",
                   policy.state_dim());
  }
  // The policy against the plant: each mismatch names the policy's key at its line and the
  // config key it must fit at its line.
  const auto& sim = config.simulation;
  const std::string plant_key = config.simulation.has_plant ? "simulation.plant.model" : "model";
  const std::string plant_at = plant_key + " at " + config.Where(plant_key);
  std::vector<io::ConfigIssue> issues;
  if (observation.dim == 0 && policy.state_dim() != plant.state_dim())
    issues.push_back({policy_file.Where("problem.state_dim"), "problem.state_dim",
                      "expected the plant's n = " + std::to_string(plant.state_dim()) + " (" + plant_at +
                          "), found the policy's n = " + std::to_string(policy.state_dim())});
  if (policy.control_dim() != plant.control_dim())
    issues.push_back({policy_file.Where("problem.control_dim"), "problem.control_dim",
                      "expected the plant's m = " + std::to_string(plant.control_dim()) + " (" + plant_at +
                          "), found the policy's m = " + std::to_string(policy.control_dim())});
  if (policy.horizon() < plant.horizon)
    issues.push_back({policy_file.Where("problem.horizon"), "problem.horizon",
                      "expected a policy horizon of at least the config's horizon " + std::to_string(plant.horizon) +
                          " (at " + config.Where("horizon") + "), found " + std::to_string(policy.horizon()) +
                          " (the policy horizon is shorter)"});
  // The config reader cannot bound the blocks (the policy's k may differ from the config's);
  // a block the policy does not have would silently select no gain, so it is an input error.
  if (sim.feedback.mode == FeedbackSelection::Mode::kSelected && !sim.feedback.all_blocks)
    for (int j : sim.feedback.blocks)
      if (j >= policy.num_blocks()) {
        issues.push_back({config.Where("simulation.feedback.blocks"), "simulation.feedback.blocks",
                          "expected delay blocks j in 0.." + std::to_string(policy.num_blocks() - 1) +
                              " (the policy has k = " + std::to_string(policy.num_blocks() - 1) +
                              ", problem.delay_steps at " + policy_file.Where("problem.delay_steps") +
                              "), found " + std::to_string(j)});
        break;
      }
  if (!issues.empty()) {
    ReportConfigError(io::ConfigError(issues), o.config_path);
    return kExitInvalidInput;
  }
  if (std::abs(policy_file.dt - plant.time_step) > 1e-12 * plant.time_step)
    spdlog::warn("policy was solved with dt = {}, the plant steps with dt = {}", policy_file.dt, plant.time_step);
  ApplyFeedbackSelection(sim.feedback, policy);
  if (o.verbose) spdlog::info("resolved config: {}", io::ToJson(config).dump());

  try {
    io::CheckMemoryBudget(io::EstimateSimulateMemory(config, plant, policy.num_blocks()), o.max_memory, config.memory_limit, o.config_path);
  } catch (const io::ConfigError& e) {
    ReportConfigError(e, o.config_path);
    return kExitInvalidInput;
  }
  SimulationOptions options;
  options.samples = sim.samples;
  options.seed = sim.seed;
  options.noise_sigma = sim.noise;
  options.divergence_bound = sim.divergence_bound;
  options.threads = sim.threads;
  const auto start = std::chrono::steady_clock::now();
  const auto samples = SimulatePolicy(plant, policy, options, observation);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  nlohmann::json extra = {{"policy", {{"file", o.policy_path}, {"delay_steps", policy_file.delay_steps},
                                       {"solved_cost", policy_file.final_cost}, {"status", policy_file.status}}},
                          {"plant", {{"delay_steps", plant.num_delays()}, {"dt", plant.time_step}}},
                          {"horizon", plant.horizon},
                          {"seed", sim.seed},
                          {"config", io::ToJson(config)}};
  io::SimulationOutput output{plant, policy, samples, io::ToJson(sim.feedback), sim.noise, extra, observation};
  const nlohmann::json summary = io::SimulationSummary(output);
  try {
    const io::WriteReport report = io::WriteSimulationOutput(output, directory);
    if (!report.warning.empty()) spdlog::warn("{}", report.warning);
  } catch (const io::OutputRefused& e) {
    spdlog::error("output: {}", e.what());
    return kExitInvalidInput;
  } catch (const std::exception& e) {
    spdlog::error("writing {}: {}", directory, e.what());
    return kExitInternalError;
  }
  if (!o.quiet) {
    const auto& cost = summary["cost"];
    spdlog::info("{} samples ({} diverged) in {:.3f} s; cost mean {} (median {}), final-state error mean {}",
                 samples.size(), summary["diverged"].get<int>(), seconds, cost["mean"].dump(),
                 cost["median"].dump(), summary["final_state_error"]["mean"].dump());
    spdlog::info("wrote {}/ (samples.csv, stats.csv, summary.json)", directory);
  }
  return kExitSuccess;
}

}  // namespace ddpd::app
