#pragma once
// The YAML training config of `ddpd train` as plain structs, with every default filled in, and
// its strict reader (unknown keys, wrong types and out-of-range values are all reported at once,
// each with file:line:column or the --set option that caused it).
//
//   pendulum: {mass, length, damping, gravity, dt, substeps, observation_scale}
//   data:     {trajectories, steps, input_bound, sinusoid_fraction, min_frequency,
//              max_frequency, validation_fraction, seed}
//   network:  {delay_steps, units, visible, init_gain}
//   training: {epochs, batch_size, learning_rate, final_learning_rate, beta1, beta2, epsilon,
//              gradient_clip, keep, seed, threads}
//   output:   {weights}

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "ddpd/io/config_error.hpp"
#include "ddpd/io/problem_config.hpp"  // Override, ParseOverride
#include "ddpd/models/pendulum.hpp"
#include "ddpd/io/model_registry.hpp"
#include "ddpd/train/sequence_data.hpp"
#include "ddpd/train/rnn_trainer.hpp"

namespace ddpd::io {

struct NetworkConfig {
  int delay_steps = 3;   // k: the network sees k+1 states
  int units = 32;        // n: visible + hidden
  int visible = 2;       // the pendulum's (sin, -cos) coordinates
  double init_gain = 1.0;
};

struct TrainConfig {
  std::string source;                  // the config file path
  PendulumParameters pendulum;         // the plant (the pendulum: section)
  train::DataOptions data;             // data: trajectories, steps, validation_fraction, seed
  train::ExcitationOptions excitation; // data: input_bound, sinusoid_fraction, min/max_frequency
  NetworkConfig network;
  train::TrainingOptions training;     // threads 0 in the file means "all cores": see threads_auto
  bool threads_auto = false;
  std::string weights_path;            // output.weights; default out/<config stem>.json
  bool timings = true;                 // output.timings: false writes wall_time_s as null
  double memory_limit = 0;             // limits.memory in bytes; 0: the default budget
};

// Reads, applies overrides (--set key.path=value) and validates. Throws ConfigError listing
// every issue found.
TrainConfig LoadTrainConfig(const std::string& path, const std::vector<Override>& overrides = {});
TrainConfig ParseTrainConfig(const std::string& yaml_text, const std::string& source,
                             const std::vector<Override>& overrides = {});

// The resolved config (every default filled in), as recorded in the weights file.
nlohmann::json ToJson(const TrainConfig& config);

// The plant the data comes from, built through the model registry, and what the network sees
// of it (the registry entry's PlantObservation).
struct TrainingPlant {
  ModelConfig model;
  std::shared_ptr<const DelayedDynamics> dynamics;
  std::shared_ptr<const Observation> observation;
  Matrix rest_history;  // the plant's at-rest window
  train::PlantUnderObservation View() const { return {dynamics.get(), rest_history, model.dt, observation.get()}; }
};
TrainingPlant BuildTrainingPlant(const TrainConfig& config);

// A data set generated from config that training cannot use (a non-finite state or input: the
// plant's integration blew up, e.g. pendulum.dt: 1e10, or the inputs overflow, e.g.
// data.input_bound: 1e308) is a bad config: a ConfigError naming the keys that drive it.
void CheckGeneratedData(const TrainConfig& config, const train::SplitDataset& data);

// The initial network's options for this config and plant (`ddpd train` starts from these).
train::InitOptions InitialNetworkOptions(const TrainConfig& config, const TrainingPlant& plant);

}  // namespace ddpd::io
