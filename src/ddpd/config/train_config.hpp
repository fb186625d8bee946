// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The YAML training config of `ddpd train` as plain structs, with every default filled in, and
// its strict reader (unknown keys, wrong types and out-of-range values are all reported at once,
// each with file:line:column or the --set option that caused it).
//
//   plant:       any model section of the registry (type: pendulum | cartpole | ode | ...)
//   observation: {type: <the plant's built-in map> | state} or {expressions: [...]}
//   excitation:  {sinusoid_fraction, input_bound (one per control, or one for all),
//                 min_frequency, max_frequency}
//   data:        {trajectories, steps, validation_fraction, seed}
// The earlier form still reads the same: `pendulum: {mass, length, damping, gravity, dt,
// substeps, observation_scale}` is `plant: {type: pendulum, ...}` (the default when neither is
// given), and the excitation keys may stand in `data:` instead of `excitation:`.
//   network:  {delay_steps, units, visible, init_gain}
//   training: {epochs, batch_size, learning_rate, final_learning_rate, beta1, beta2, epsilon,
//              gradient_clip, keep, seed, threads}
//   output:   {weights}

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "ddpd/config/config_error.hpp"
#include "ddpd/config/observation_config.hpp"
#include "ddpd/config/problem_config.hpp"  // Override, ParseOverride
#include "ddpd/config/registry/model_registry.hpp"
#include "ddpd/models/pendulum.hpp"
#include "ddpd/train/rnn_trainer.hpp"
#include "ddpd/train/sequence_data.hpp"

namespace ddpd::io {

struct TrainConfig {
  std::string source;                   // the config file path
  ModelConfig plant;                    // the plant (plant: section, or the pendulum: section)
  std::string plant_key = "plant";      // "pendulum" when the earlier pendulum: section gave it
  ObservationChoice observation;        // what the network sees (default: the plant's own map)
  train::DataOptions data;              // data: trajectories, steps, validation_fraction, seed
  train::ExcitationOptions excitation;  // data: input_bound, sinusoid_fraction, min/max_frequency
  // network: delay_steps (k), units (state_dim: visible + hidden), visible (visible_dim, the
  // observation's dimension), init_gain (gain). Its control_dim, input_scale and seed come from
  // the plant, the excitation and training.seed (InitialNetworkOptions).
  train::InitOptions network;
  train::TrainingOptions training;  // threads 0 in the file means "all cores": see threads_auto
  bool threads_auto = false;
  std::string weights_path;  // output.weights; default out/<config stem>.json
  bool timings = true;       // output.timings: false writes wall_time_s as null
  double memory_limit = 0;   // limits.memory in bytes; 0: the default budget
};

// Reads, applies overrides (--set key.path=value) and validates. Throws ConfigError listing
// every issue found.
TrainConfig LoadTrainConfig(const std::string& path, const std::vector<Override>& overrides = {});
TrainConfig ParseTrainConfig(const std::string& yaml_text, const std::string& source,
                             const std::vector<Override>& overrides = {});

// The files a training run reads, as (kind, path): the config itself and the plant's weights
// files (a network plant, and the plants it records). The weights output must spare them.
std::vector<std::pair<std::string, std::string>> InputFiles(const TrainConfig& config);

// The resolved config (every default filled in), as recorded in the weights file.
nlohmann::json ToJson(const TrainConfig& config);

// The plant the data comes from, built through the model registry, and what the network sees
// of it (the registry entry's PlantObservation).
struct TrainingPlant {
  ModelConfig model;
  std::shared_ptr<const DelayedDynamics> dynamics;
  std::shared_ptr<const Observation> observation;
  Matrix rest_history;  // the plant's at-rest window
  train::PlantUnderObservation View() const {
    return {dynamics.get(), rest_history, model.dt, observation.get()};
  }
};
TrainingPlant BuildTrainingPlant(const TrainConfig& config);

// A data set generated from config that training cannot use (a non-finite state or input: the
// plant's integration blew up, e.g. plant.dt: 1e10, or the inputs overflow, e.g.
// data.input_bound: 1e308) is a bad config: a ConfigError naming the keys that drive it.
void CheckGeneratedData(const TrainConfig& config, const train::SplitDataset& data);

// The initial network's options for this config and plant (`ddpd train` starts from these).
train::InitOptions InitialNetworkOptions(const TrainConfig& config, const TrainingPlant& plant);

}  // namespace ddpd::io
