// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/commands/mpc_command.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>

#include "ddpd/commands/config_loading.hpp"
#include "ddpd/commands/non_finite_report.hpp"
#include "ddpd/config/memory_estimate.hpp"
#include "ddpd/config/registry/problem_builder.hpp"
#include "ddpd/output/mpc_writer.hpp"
#include "ddpd/output/output_directory.hpp"
#include "ddpd/sim/closed_loop_constraints.hpp"
#include "ddpd/sim/plant_fit.hpp"
#include "ddpd/sim/time_origin.hpp"

namespace ddpd::commands {

int RunMpc(const MpcCommandOptions& o) {
  LoadedProblemConfig loaded = LoadConfigAndControls(o.config_path, o.overrides);
  if (loaded.exit_code != kExitSuccess) return loaded.exit_code;
  io::ProblemConfig& config = loaded.config;
  if (o.no_timings) config.output.timings = false;
  io::MpcConfig& mpc = config.mpc;
  if (!mpc.present) {  // every key has a default: no section is the defaults
    mpc.receding_horizon.steps = mpc.receding_horizon.horizon = config.horizon;
  }
  const std::string directory =
      o.output_directory.empty() ? config.output.directory + "_mpc" : o.output_directory;
  if (const int code = CheckOutputDirectoryOrReport(directory, io::InputFiles(config));
      code != kExitSuccess)
    return code;
  Problem model, plant;
  try {
    model = io::BuildProblem(config);
    plant = io::BuildMpcPlant(config);
  } catch (const io::ConfigError& e) {
    ReportConfigError(e, o.config_path);
    return kExitInvalidInput;
  }
  const io::ModelConfig& plant_model = mpc.has_plant ? mpc.plant_model : config.model;
  const std::string plant_key = mpc.has_plant ? "mpc.plant.model" : "model";
  // A network model on a plant it sees through an observation: the observer's window.
  PlantObservation observation;
  const auto report = [&](const std::string& key, const std::string& why) {
    ReportConfigError(io::ConfigError({{config.Where(key), key, why}}), o.config_path);
    return kExitInvalidInput;
  };
  if (model.state_dim() != plant.state_dim()) {
    const auto map = io::BuiltinObservation(plant_model);
    if (const std::string why = MpcObservationIssue(model, plant, map.get(), plant_model.type,
                                                    "model at " + config.Where("model"));
        !why.empty())
      return report(plant_key, why);
    observation.map = map;
    observation.network = model.dynamics;
    observation.network_history = model.initial_history;
    observation.network_time_step = model.time_step;
    observation.observer_settings = mpc.observer_settings;
    const bool kalman = mpc.observer_settings.correction == ObserverCorrection::kKalman;
    if (!o.quiet)
      spdlog::info(
          "model n = {}, the {} plant n = {}: each re-solve starts from the network observer's "
          "window ({})",
          model.state_dim(), plant_model.type, plant.state_dim(),
          kalman ? fmt::format("observer kalman: a Kalman filter on the window corrects all {} "
                               "states from the {} observation's {} coordinates",
                               model.state_dim(), map->name(), map->dim())
                 : fmt::format("observer network: the {} observation replaces the {} visible "
                               "states",
                               map->name(), map->dim()));
  } else if (const std::string why = MpcObserverIssue(model, plant, mpc.observer_given);
             !why.empty()) {
    return report("mpc.observer", why);
  }
  if (const std::string why = MpcControlIssue(model, plant); !why.empty())
    return report(plant_key, why);
  if (std::abs(model.time_step - plant.time_step) > 1e-12 * plant.time_step)
    spdlog::warn("the model steps with dt = {}, the plant with dt = {}", model.time_step,
                 plant.time_step);
  if (o.verbose) spdlog::info("resolved config: {}", io::ToJson(config).dump());
  if (const int code =
          CheckMemoryOrReport([&] { return io::EstimateMpcMemory(config, model, plant); },
                              o.max_memory, config.memory_limit, o.config_path);
      code != kExitSuccess)
    return code;

  const RecedingHorizonOptions& options = mpc.receding_horizon;
  if (!o.quiet)
    spdlog::info(
        "mpc: {} samples x {} steps, horizon {}{}, re-solve every {} step{} with at most {} "
        "iterations "
        "(first solve {}), noise {}",
        options.samples, options.steps, options.horizon, options.shrinking ? " (shrinking)" : "",
        options.resolve_every, options.resolve_every == 1 ? "" : "s", options.max_iterations,
        config.solver.max_iterations, options.noise_sigma);
  const int every = std::max(1, options.samples / 10);
  const auto progress = [&](int done) {
    if (!o.quiet && (done % every == 0 || done == options.samples))
      spdlog::info("{}/{} samples done", done, options.samples);
  };
  RecedingHorizonResult result;
  const auto start = std::chrono::steady_clock::now();
  try {
    result = RunRecedingHorizon(model, config.solver, loaded.initial_controls, plant, options,
                                observation, progress);
  } catch (const NonFinitePlanError& e) {
    // The re-solve's problem, at the absolute time of its steps.
    Problem resolve = model;
    resolve.horizon = static_cast<int>(e.plan.controls.cols());
    const auto origin = std::make_shared<TimeOrigin>();
    origin->step = e.step;
    spdlog::error(
        "{}; nothing was written",
        NonFiniteMessage(fmt::format("mpc: sample {}, re-solve at step {}", e.sample, e.step),
                         config, ShiftedInTime(resolve, origin), e.plan));
    return kExitNoSolution;
  } catch (const std::exception& e) {
    spdlog::error("mpc: {}; nothing was written", e.what());
    return kExitInternalError;
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  nlohmann::json extra = {
      {"steps", options.steps},
      {"horizon", options.horizon},
      {"shrinking", options.shrinking},
      {"resolve_every", options.resolve_every},
      {"max_iterations", options.max_iterations},
      {"noise", options.noise_sigma},
      {"seed", options.seed},
      {"observer", observation.observer() ? io::ObserverJson(observation.observer_settings)
                                          : nlohmann::json("none")},
      {"plant", {{"delay_steps", plant.num_delays()}, {"dt", plant.time_step}}},
      {"output", {{"directory", directory}}},
      {"config", io::ToJson(config, directory)}};
  io::MpcOutput output{plant, result, observation, {}, config.output.timings, extra};
  if (const auto* pole = plant_model.As<io::UprightPlant>()) {
    const std::shared_ptr<const io::UprightPlant> upright(plant_model.spec,
                                                          pole);  // shares the spec's lifetime
    output.upright_error_deg = [upright](ConstVectorRef x) -> std::optional<double> {
      return upright->UprightAngleErrorDeg(x);
    };
  }
  // The constraints re-solved at every step, judged on the closed loop: in the model's state
  // layout, which the plant's is unless the model is seen through an observation.
  const bool judged = !model.constraints.empty() && observation.dim() == 0;
  if (judged) {
    std::vector<const SampleOutcome*> runs;
    for (const MpcSampleOutcome& sample : result.samples) runs.push_back(&sample.run);
    output.constraint_violations = ClosedLoopViolations(model, runs);
    output.constraint_tolerance = config.solver.constraints.tolerance;
  }
  const nlohmann::json summary = io::MpcSummary(output);
  if (const int written =
          WriteAndReport(directory, [&] { return io::WriteMpcOutput(output, directory); });
      written != kExitSuccess)
    return written;
  if (!o.quiet) {
    spdlog::info(
        "{} samples ({} diverged) in {:.3f} s; cost mean {} (median {}), final-state error mean {}",
        result.samples.size(), summary["diverged"].get<int>(), seconds,
        summary["cost"]["mean"].dump(), summary["cost"]["median"].dump(),
        summary["final_state_error"]["mean"].dump());
    if (summary.contains("final_angle_error_deg"))
      spdlog::info("final angle from upright: mean {} deg, max {} deg",
                   summary["final_angle_error_deg"]["mean"].dump(),
                   summary["final_angle_error_deg"]["max"].dump());
    if (judged) {
      const auto& v = summary["constraint_violation"];
      spdlog::info(
          "constraints on the closed loop: largest violation mean {}, max {} ({} of {} "
          "samples above the tolerance {})",
          v["mean"].dump(), v["max"].dump(), v["violated_samples"].get<int>(),
          result.samples.size(), output.constraint_tolerance);
    }
    if (config.output.timings && summary["resolve_time_s"]["p95"].is_number())
      spdlog::info(
          "re-solve time median {:.3f} ms, p95 {:.3f} ms, max {:.3f} ms; real-time factor dt/p95 = "
          "{:.1f}",
          1e3 * summary["resolve_time_s"]["median"].get<double>(),
          1e3 * summary["resolve_time_s"]["p95"].get<double>(),
          1e3 * summary["resolve_time_s"]["max"].get<double>(),
          summary["real_time_factor"].get<double>());
    spdlog::info("wrote {}/ (samples.csv, steps.csv, summary.json)", directory);
  }
  return kExitSuccess;
}

}  // namespace ddpd::commands
