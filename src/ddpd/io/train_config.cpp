#include "ddpd/io/train_config.hpp"

#include "ddpd/io/config_document.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "ddpd/io/model_types/pendulum.hpp"
#include "ddpd/io/yaml_reader.hpp"

namespace ddpd::io {
namespace {

void ReadData(MapReader& map, train::DataOptions& d, train::ExcitationOptions& e) {
  d.trajectories = static_cast<int>(IntegerIn(map, "trajectories", d.trajectories, 1, 10'000'000));
  d.steps = static_cast<int>(IntegerIn(map, "steps", d.steps, 1, 100'000));
  e.input_bound = {NumberIn(map, "input_bound", e.input_bound.front(), 0, false)};
  e.sinusoid_fraction = NumberIn(map, "sinusoid_fraction", e.sinusoid_fraction, 0, false, 1, false);
  e.min_frequency = NumberIn(map, "min_frequency", e.min_frequency, 0, false);
  e.max_frequency = NumberIn(map, "max_frequency", e.max_frequency, 0, false);
  if (e.max_frequency < e.min_frequency)
    map.log().Add(map.Has("max_frequency") ? map.Get("max_frequency") : map.Get("min_frequency"),
                  map.PathOf(map.Has("max_frequency") ? "max_frequency" : "min_frequency"),
                  "expected min_frequency <= max_frequency, found " + DescribeNumber(e.min_frequency) + " > " +
                      DescribeNumber(e.max_frequency));
  d.validation_fraction = NumberIn(map, "validation_fraction", d.validation_fraction, 0, false, 1, true);
  if (d.validation_fraction > 0 && d.trajectories < 2)
    map.log().Add(map.Has("validation_fraction") ? map.Get("validation_fraction") : map.node(),
                  map.PathOf("validation_fraction"),
                  "a validation split needs at least 2 trajectories (set validation_fraction: 0)");
  d.seed = static_cast<uint64_t>(IntegerIn(map, "seed", 0, 0, std::numeric_limits<long long>::max()));
  map.Finish();
}

void ReadNetwork(MapReader& map, NetworkConfig& n) {
  n.delay_steps = static_cast<int>(IntegerIn(map, "delay_steps", n.delay_steps, 0, 1000));
  n.visible = static_cast<int>(IntegerIn(map, "visible", n.visible, 2, 2, " (the pendulum's sin, -cos coordinates)"));
  n.units = static_cast<int>(IntegerIn(map, "units", n.units, n.visible, 4096, " (visible + hidden units)"));
  n.init_gain = NumberIn(map, "init_gain", n.init_gain, 0, false);
  map.Finish();
}

void ReadTraining(MapReader& map, train::TrainingOptions& t, bool& threads_auto) {
  t.epochs = static_cast<int>(IntegerIn(map, "epochs", t.epochs, 1, 10'000'000));
  t.batch_size = static_cast<int>(IntegerIn(map, "batch_size", t.batch_size, 1, 10'000'000));
  t.learning_rate = NumberIn(map, "learning_rate", t.learning_rate, 0, true);
  t.final_learning_rate = NumberIn(map, "final_learning_rate", t.learning_rate, 0, true);
  t.beta1 = NumberIn(map, "beta1", t.beta1, 0, false, 1, true);
  t.beta2 = NumberIn(map, "beta2", t.beta2, 0, false, 1, true);
  t.epsilon = NumberIn(map, "epsilon", t.epsilon, 0, true);
  t.gradient_clip = NumberIn(map, "gradient_clip", t.gradient_clip, 0, false);
  if (auto keep = map.Choice("keep", {"best", "last"}, false)) t.keep_best = *keep == "best";
  t.seed = static_cast<uint64_t>(IntegerIn(map, "seed", 0, 0, std::numeric_limits<long long>::max()));
  const long long threads = IntegerIn(map, "threads", 1, 0, 1024, " (0: all cores)");
  threads_auto = threads == 0;
  t.threads = threads == 0 ? 1 : static_cast<int>(threads);  // the command resolves 0
  map.Finish();
}


}  // namespace

TrainConfig ParseTrainConfig(const std::string& yaml_text, const std::string& source,
                             const std::vector<Override>& overrides) {
  IssueLog log(source);
  const YAML::Node document = ParseDocument(yaml_text, source, overrides, log, "");  // empty: defaults
  TrainConfig config;
  config.source = source;
  MapReader root(log, document, "");
  MapReader pendulum = root.Map("pendulum");
  ReadPendulumParameters(pendulum, config.pendulum);
  pendulum.Finish();
  MapReader data = root.Map("data");
  ReadData(data, config.data, config.excitation);
  MapReader network = root.Map("network");
  ReadNetwork(network, config.network);
  MapReader training = root.Map("training");
  ReadTraining(training, config.training, config.threads_auto);
  if (root.Has("limits")) {
    MapReader limits = root.Map("limits");
    config.memory_limit = limits.ByteSize("memory");
    limits.Finish();
  }
  MapReader output = root.Map("output");
  config.weights_path =
      output.String("weights", false).value_or("out/" + std::filesystem::path(source).stem().string() + ".json");
  if (config.weights_path.empty())
    log.Add(output.Get("weights"), "output.weights", "expected a file path, found an empty string");
  if (auto timings = output.Choice("timings", {"true", "false"}, false)) config.timings = *timings == "true";
  output.Finish();
  root.Finish();
  if (!log.empty()) throw ConfigError(log.issues());
  return config;
}

TrainConfig LoadTrainConfig(const std::string& path, const std::vector<Override>& overrides) {
  return ParseTrainConfig(ReadConfigText(path), path, overrides);
}

nlohmann::json ToJson(const TrainConfig& c) {
  const auto& d = c.data;
  const auto& e = c.excitation;
  const auto& n = c.network;
  const auto& t = c.training;
  return {
      {"pendulum", PendulumParametersJson(c.pendulum, /*with_dt=*/true)},
      {"data",
       {{"trajectories", d.trajectories}, {"steps", d.steps}, {"input_bound", e.input_bound.front()},
        {"sinusoid_fraction", e.sinusoid_fraction}, {"min_frequency", e.min_frequency},
        {"max_frequency", e.max_frequency}, {"validation_fraction", d.validation_fraction}, {"seed", d.seed}}},
      {"network",
       {{"delay_steps", n.delay_steps}, {"units", n.units}, {"visible", n.visible}, {"init_gain", n.init_gain}}},
      {"training",
       {{"epochs", t.epochs}, {"batch_size", t.batch_size}, {"learning_rate", t.learning_rate},
        {"final_learning_rate", t.final_learning_rate}, {"beta1", t.beta1}, {"beta2", t.beta2},
        {"epsilon", t.epsilon}, {"gradient_clip", t.gradient_clip}, {"keep", t.keep_best ? "best" : "last"},
        {"seed", t.seed}, {"threads", c.threads_auto ? 0 : t.threads}}},
      {"output", {{"weights", c.weights_path}, {"timings", c.timings}}},
  };
}

TrainingPlant BuildTrainingPlant(const TrainConfig& config) {
  TrainingPlant plant;
  auto spec = std::make_shared<PendulumModelSpec>();
  spec->parameters = config.pendulum;
  plant.model.type = PendulumModelType().name;
  plant.model.dt = config.pendulum.dt;
  plant.model.state_dim = 2;
  plant.model.control_dim = 1;
  plant.model.spec = spec;
  plant.dynamics = BuildDynamics(plant.model);
  plant.observation = spec->PlantObservation();
  if (const std::string why = spec->RestHistory(plant.model, plant.rest_history); !why.empty())
    throw std::invalid_argument(why);
  return plant;
}

void CheckGeneratedData(const TrainConfig& config, const train::SplitDataset& data) {
  for (const auto* set : {&data.train, &data.validation}) {
    const std::string why = set->Validate();
    if (why.empty()) continue;
    const auto& p = config.pendulum;
    throw ConfigError({{config.source, "pendulum.dt",
                        "the generated " + std::string(set == &data.train ? "training" : "validation") +
                            " data is not finite (" + why + "): the pendulum's integration or its inputs " +
                            "overflow with pendulum.dt = " + DescribeNumber(p.dt) + ", pendulum.substeps = " +
                            std::to_string(p.substeps) + ", data.input_bound = " + DescribeNumber(config.excitation.input_bound.front()) +
                            "; choose a smaller pendulum.dt or data.input_bound"}});
  }
}

train::InitOptions InitialNetworkOptions(const TrainConfig& config, const TrainingPlant& plant) {
  train::InitOptions init;
  init.delay_steps = config.network.delay_steps;
  init.state_dim = config.network.units;
  init.visible_dim = config.network.visible;
  init.control_dim = plant.dynamics->control_dim();
  init.gain = config.network.init_gain;
  const double bound = *std::max_element(config.excitation.input_bound.begin(), config.excitation.input_bound.end());
  init.input_scale = bound > 0 ? bound : 1.0;
  init.seed = config.training.seed;
  return init;
}

}  // namespace ddpd::io
