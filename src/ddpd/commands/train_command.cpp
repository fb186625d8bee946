// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/commands/train_command.hpp"

#include <spdlog/spdlog.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "ddpd/commands/config_loading.hpp"
#include "ddpd/commands/exit_codes.hpp"
#include "ddpd/commands/interrupt_notice.hpp"
#include "ddpd/config/memory_estimate.hpp"
#include "ddpd/config/train_config.hpp"
#include "ddpd/core/parallel_for.hpp"
#include "ddpd/formats/rnn_weights_file.hpp"
#include "ddpd/plants/expression_observation.hpp"
#include "ddpd/plants/pendulum_observation.hpp"
#include "ddpd/train/rnn_trainer.hpp"
#include "ddpd/train/sequence_data.hpp"

namespace ddpd::commands {
namespace {
namespace fs = std::filesystem;

std::string Duration(double seconds) {
  const long long s = std::llround(std::max(0.0, seconds));
  char text[32];
  if (s >= 3600)
    std::snprintf(text, sizeof text, "%lld:%02lld:%02lld", s / 3600, s / 60 % 60, s % 60);
  else
    std::snprintf(text, sizeof text, "%lld:%02lld", s / 60, s % 60);
  return text;
}

nlohmann::json HistoryJson(const std::vector<train::EpochRecord>& history) {
  nlohmann::json loss = nlohmann::json::array(), validation = nlohmann::json::array();
  for (const auto& r : history) {
    loss.push_back(r.train_loss);
    validation.push_back(std::isfinite(r.validation_rmse) ? nlohmann::json(r.validation_rmse)
                                                          : nlohmann::json());
  }
  return {{"train_loss", loss}, {"validation_rmse", validation}};
}

}  // namespace

int RunTrain(const TrainCommandOptions& o) {
  io::TrainConfig config;
  try {
    std::vector<io::Override> overrides;
    for (const auto& text : o.overrides) overrides.push_back(io::ParseOverride(text));
    config = io::LoadTrainConfig(o.config_path, overrides);
  } catch (const io::ConfigError& e) {
    ReportConfigError(e, o.config_path);
    return kExitInvalidInput;
  }
  if (!o.weights_path.empty()) config.weights_path = o.weights_path;
  if (o.no_timings) config.timings = false;
  // Every input reachable from the config (the config, a network plant's weights file and the
  // plants it records) is refused as the output.
  if (const std::string why =
          io::CheckWeightsOutputPath(config.weights_path, io::InputFiles(config));
      !why.empty()) {
    spdlog::error("output: {}", why);
    return kExitInvalidInput;
  }
  if (config.threads_auto) config.training.threads = HardwareThreads();
  if (const int code = CheckMemoryOrReport([&] { return io::EstimateTrainMemory(config); },
                                           o.max_memory, config.memory_limit, o.config_path);
      code != kExitSuccess)
    return code;

  const auto start = std::chrono::steady_clock::now();
  train::SplitDataset data;
  train::TrainingResult result;
  RnnWeights initial;
  io::TrainingPlant plant;
  try {
    plant = io::BuildTrainingPlant(config);
    data = train::GenerateSequenceData(plant.View(), config.excitation, config.data);
    io::CheckGeneratedData(config, data);
    const train::InitOptions init = io::InitialNetworkOptions(config, plant);
    initial = train::InitialWeights(init, plant.observation->RestValue());
  } catch (const std::invalid_argument& e) {
    spdlog::error("{}: {}", o.config_path, e.what());
    return kExitInvalidInput;
  } catch (const io::ConfigError& e) {
    ReportConfigError(e, o.config_path);
    return kExitInvalidInput;
  }
  const double data_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (o.verbose) {
    spdlog::info("resolved config: {}", io::ToJson(config).dump());
    spdlog::info(
        "data: {} training + {} validation trajectories of {} steps ({:.2f} s); network: k = {}, "
        "n = {} ({} visible), {} threads",
        data.train.size(), data.validation.size(), config.data.steps, data_seconds,
        config.network.delay_steps, config.network.state_dim, config.network.visible_dim,
        config.training.threads);
  }

  result = train::TrainRnn(
      initial, data.train, data.validation, config.training, [&](const train::EpochRecord& r) {
        if (o.quiet) return;
        std::fprintf(stderr, "epoch %*d/%d  loss %.4e  val RMSE %.4e%s  lr %.2e  %s  ETA %s\n",
                     static_cast<int>(std::to_string(r.epochs).size()), r.epoch, r.epochs,
                     r.train_loss, r.validation_rmse, r.best ? "*" : " ", r.learning_rate,
                     Duration(r.seconds).c_str(), Duration(r.eta_seconds).c_str());
        std::fflush(stderr);
      });
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const bool has_validation = data.validation.size() > 0;
  if (!std::isfinite(result.train_rmse) || !result.weights.Validate().empty()) {
    spdlog::error(
        "training diverged (non-finite loss or weights); nothing was written. Try a smaller "
        "training.learning_rate or training.gradient_clip");
    return kExitNoSolution;
  }

  io::RnnWeightsFile file;
  file.weights = result.weights;
  file.dt = plant.model.dt;
  // The plant and the observation, so that solve and simulate drive the true plant through the
  // same map with no extra keys.
  file.observation_kind =
      plant.observation->name() == "identity" ? "state" : plant.observation->name();
  file.observation_extra = {{"plant", io::ToJson(plant.model)}};
  if (const auto* pendulum =
          dynamic_cast<const PendulumPositionObservation*>(plant.observation.get()))
    file.observation_scale = pendulum->scale();
  if (const auto* expressions =
          dynamic_cast<const ExpressionObservation*>(plant.observation.get())) {
    file.observation_extra["expressions"] = expressions->expressions();
    file.observation_extra["state_names"] = expressions->state_names();
  }
  const Vector rest = plant.observation->RestValue();
  file.training = {
      {"tool", "ddpd train"},
      {"ddpd_version", DDPD_VERSION},
      {"config_file", o.config_path},
      {"config", io::ToJson(config)},
      {"initial_window",
       {{"blocks", config.network.delay_steps + 1},
        {"visible", std::vector<double>(rest.data(), rest.data() + rest.size())},
        {"hidden", 0.0},
        {"note",
         "every sequence starts from [the plant's rest observed; hidden = 0] repeated k+1 times"}}},
      {"train_sequences", data.train.size()},
      {"validation_sequences", data.validation.size()},
      {"steps", config.data.steps},
      {"epochs", config.training.epochs},
      {"kept_epoch", result.best_epoch},
      {"final_train_loss", result.history.back().train_loss},
      {"train_rmse", result.train_rmse},
      {"validation_rmse",
       has_validation ? nlohmann::json(result.validation_rmse) : nlohmann::json()},
      {"validation_metric", "RMSE of the visible states over the whole open-loop rollout (" +
                                std::to_string(config.data.steps) + " steps) from the rest window"},
      {"wall_time_s", config.timings ? nlohmann::json(wall) : nlohmann::json()},
      {"threads", config.training.threads},
      {"seed", {{"data", config.data.seed}, {"training", config.training.seed}}},
      {"history", HistoryJson(result.history)},
  };
  try {
    const fs::path parent = fs::absolute(config.weights_path).parent_path();
    fs::create_directories(parent);
    OutputNotice notice(config.weights_path);
    io::SaveRnnWeightsFile(config.weights_path, file);
    notice.Written();
  } catch (const io::OutputRefused& e) {
    spdlog::error("output: {} (checked again before replacing); nothing was written", e.what());
    return kExitInvalidInput;
  } catch (const std::exception& e) {
    spdlog::error("writing {}: {}", config.weights_path, e.what());
    return kExitInternalError;
  }
  if (!o.quiet) {
    if (has_validation)
      spdlog::info(
          "kept epoch {}: train RMSE {:.4e}, validation RMSE {:.4e} ({} steps open loop), {:.1f} s",
          result.best_epoch, result.train_rmse, result.validation_rmse, config.data.steps, wall);
    else
      spdlog::info("kept epoch {}: train RMSE {:.4e}, {:.1f} s", result.best_epoch,
                   result.train_rmse, wall);
    spdlog::info("wrote {}", config.weights_path);
  }
  return kExitSuccess;
}

}  // namespace ddpd::commands
