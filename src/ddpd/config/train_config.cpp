// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/config/train_config.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "ddpd/config/config_document.hpp"
#include "ddpd/config/registry/model_types/pendulum.hpp"
#include "ddpd/config/yaml_reader.hpp"
#include "ddpd/expr/expression_error.hpp"

namespace ddpd::io {
namespace {

// One excitation key: from excitation: or (the earlier form) data:, not both.
MapReader& ExcitationSource(MapReader& excitation, MapReader& data, const std::string& key) {
  if (excitation.Has(key) && data.Has(key)) {
    data.log().Add(data.Get(key), data.PathOf(key),
                   "given twice: in excitation: (at " +
                       excitation.log().LocationOf(excitation.Get(key), excitation.PathOf(key)) +
                       ") and here; keep the one in excitation:");
  }
  return excitation.Has(key) ? excitation : data;
}

void ReadExcitation(MapReader& excitation, MapReader& data, int controls,
                    train::ExcitationOptions& e) {
  {
    MapReader& map = ExcitationSource(excitation, data, "input_bound");
    const double fallback = e.input_bound.front();
    e.input_bound.assign(controls, fallback);
    const YAML::Node node = map.Get("input_bound");
    if (node.IsDefined() && node.IsSequence()) {
      if (auto bounds = ReadVector(map.log(), node, map.PathOf("input_bound"), controls)) {
        for (Eigen::Index c = 0; c < bounds->size(); ++c)
          if (!((*bounds)[c] >= 0) || !std::isfinite((*bounds)[c]))
            map.log().Add(node[c], map.PathOf("input_bound") + "[" + std::to_string(c) + "]",
                          "expected a finite number >= 0, found " + DescribeNumber((*bounds)[c]));
          else
            e.input_bound[c] = (*bounds)[c];
      }
    } else {
      e.input_bound.assign(controls, NumberIn(map, "input_bound", fallback, 0, false));
    }
  }
  e.sinusoid_fraction = NumberIn(ExcitationSource(excitation, data, "sinusoid_fraction"),
                                 "sinusoid_fraction", e.sinusoid_fraction, 0, false, 1, false);
  MapReader& min_map = ExcitationSource(excitation, data, "min_frequency");
  e.min_frequency = NumberIn(min_map, "min_frequency", e.min_frequency, 0, false);
  MapReader& max_map = ExcitationSource(excitation, data, "max_frequency");
  e.max_frequency = NumberIn(max_map, "max_frequency", e.max_frequency, 0, false);
  if (e.max_frequency < e.min_frequency) {
    MapReader& at = max_map.Has("max_frequency") ? max_map : min_map;
    const char* key = max_map.Has("max_frequency") ? "max_frequency" : "min_frequency";
    at.log().Add(at.Get(key), at.PathOf(key),
                 "expected min_frequency <= max_frequency, found " +
                     DescribeNumber(e.min_frequency) + " > " + DescribeNumber(e.max_frequency));
  }
}

void ReadData(MapReader& map, train::DataOptions& d) {
  d.trajectories = static_cast<int>(IntegerIn(map, "trajectories", d.trajectories, 1, 10'000'000));
  d.steps = static_cast<int>(IntegerIn(map, "steps", d.steps, 1, 100'000));
  d.validation_fraction =
      NumberIn(map, "validation_fraction", d.validation_fraction, 0, false, 1, true);
  if (d.validation_fraction > 0 && d.trajectories < 2)
    map.log().Add(map.Has("validation_fraction") ? map.Get("validation_fraction") : map.node(),
                  map.PathOf("validation_fraction"),
                  "a validation split needs at least 2 trajectories (set validation_fraction: 0)");
  d.seed =
      static_cast<uint64_t>(IntegerIn(map, "seed", 0, 0, std::numeric_limits<long long>::max()));
}

// The plant: plant: (any registry model) or the earlier pendulum: section (a pendulum).
void ReadPlant(MapReader& root, TrainConfig& config) {
  if (root.Has("plant") && root.Has("pendulum"))
    root.log().Add(
        root.Get("pendulum"), "pendulum",
        "the plant is given twice: in plant: and in pendulum: (the earlier form of plant: {type: "
        "pendulum, ...}); keep one");
  if (root.Has("plant")) {
    config.plant_key = "plant";
    MapReader plant = root.Map("plant");
    ReadModelSection(plant, config.plant);
    plant.Finish();
    return;
  }
  config.plant_key = "pendulum";
  MapReader pendulum = root.Map("pendulum");
  config.plant.type = PendulumModelType().name;
  PendulumModelType().read(pendulum, config.plant);
  pendulum.Finish();
}

// What the network sees; sets config.observation and returns its dimension (0 if unknown).
int ReadObservation(MapReader& root, TrainConfig& config) {
  MapReader map = root.Map("observation");
  ObservationChoice& choice = config.observation;
  const bool has_type = map.Has("type"), has_expressions = map.Has("expressions");
  if (has_type && has_expressions)
    map.log().Add(map.Get("expressions"), map.PathOf("expressions"),
                  "give either type: (a built-in map) or expressions:, not both");
  std::vector<YAML::Node> expression_nodes;
  if (has_expressions) {
    const YAML::Node node = map.Get("expressions");
    choice.kind = "expressions";
    if (!node.IsSequence() || node.size() == 0) {
      map.log().Add(node, map.PathOf("expressions"),
                    "expected a list of expressions of the plant's state");
    } else {
      for (std::size_t i = 0; i < node.size(); ++i) {
        expression_nodes.push_back(node[i]);
        if (!node[i].IsScalar())
          map.log().Add(node[i], map.PathOf("expressions") + "[" + std::to_string(i) + "]",
                        "expected an expression (a string)");
        else
          choice.expressions.push_back(node[i].as<std::string>());
      }
    }
  } else if (has_type) {
    if (const auto type = map.String("type", true))
      choice.kind = *type == "pendulum_positions" ? "pendulum" : *type;
  }
  map.Finish();
  if (!config.plant.spec) return 0;
  if (!has_type && !has_expressions) choice.kind = DefaultObservationKind(config.plant);
  if (choice.kind == "expressions" && choice.expressions.size() != expression_nodes.size())
    return 0;
  try {
    return BuildObservation(config.plant, choice)->dim();
  } catch (const expr::ExpressionError& e) {
    for (const expr::ExpressionIssue& issue : e.issues()) {
      const bool at_one =
          issue.index >= 0 && issue.index < static_cast<int>(expression_nodes.size());
      map.log().Add(
          at_one ? expression_nodes[issue.index] : map.Get("expressions"),
          map.PathOf("expressions") + (at_one ? "[" + std::to_string(issue.index) + "]" : ""),
          (issue.column > 0 ? "column " + std::to_string(issue.column) + ": " : std::string()) +
              "expected " + issue.expected + ", found " + issue.found +
              (issue.hint.empty() ? "" : "; " + issue.hint) + " (the " + config.plant.type +
              " plant's states: " +
              [&] {
                std::string names;
                for (const std::string& name : PlantStateNames(config.plant))
                  names += (names.empty() ? "" : ", ") + name;
                return names;
              }() +
              ")");
    }
  } catch (const std::invalid_argument& e) {
    map.log().Add(has_type ? map.Get("type") : root.Get(config.plant_key),
                  has_type ? map.PathOf("type") : config.plant_key, e.what());
  }
  return 0;
}

void ReadNetwork(MapReader& map, train::InitOptions& n, int observed) {
  n.delay_steps = static_cast<int>(IntegerIn(map, "delay_steps", n.delay_steps, 0, 1000));
  if (observed > 0)
    n.visible_dim = static_cast<int>(
        IntegerIn(map, "visible", observed, observed, observed, " (the observation's dimension)"));
  else
    map.Get("visible");  // the observation is wrong: that is the issue to report
  n.state_dim = static_cast<int>(
      IntegerIn(map, "units", n.state_dim, n.visible_dim, 4096, " (visible + hidden units)"));
  n.gain = NumberIn(map, "init_gain", n.gain, 0, false);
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
  t.seed =
      static_cast<uint64_t>(IntegerIn(map, "seed", 0, 0, std::numeric_limits<long long>::max()));
  const long long threads = IntegerIn(map, "threads", 1, 0, 1024, " (0: all cores)");
  threads_auto = threads == 0;
  t.threads = threads == 0 ? 1 : static_cast<int>(threads);  // the command resolves 0
  map.Finish();
}

}  // namespace

TrainConfig ParseTrainConfig(const std::string& yaml_text, const std::string& source,
                             const std::vector<Override>& overrides) {
  IssueLog log(source);
  const YAML::Node document =
      ParseDocument(yaml_text, source, overrides, log, "");  // empty: defaults
  TrainConfig config;
  config.source = source;
  MapReader root(log, document, "");
  ReadPlant(root, config);
  const int observed = ReadObservation(root, config);
  MapReader data = root.Map("data");
  ReadData(data, config.data);
  MapReader excitation = root.Map("excitation");
  ReadExcitation(excitation, data, config.plant.spec ? config.plant.control_dim : 1,
                 config.excitation);
  excitation.Finish();
  data.Finish();
  MapReader network = root.Map("network");
  ReadNetwork(network, config.network, observed);
  MapReader training = root.Map("training");
  ReadTraining(training, config.training, config.threads_auto);
  if (root.Has("limits")) {
    MapReader limits = root.Map("limits");
    config.memory_limit = limits.ByteSize("memory");
    limits.Finish();
  }
  MapReader output = root.Map("output");
  config.weights_path =
      output.String("weights", false)
          .value_or("out/" + std::filesystem::path(source).stem().string() + ".json");
  if (config.weights_path.empty())
    log.Add(output.Get("weights"), "output.weights", "expected a file path, found an empty string");
  if (auto timings = output.Choice("timings", {"true", "false"}, false))
    config.timings = *timings == "true";
  output.Finish();
  root.Finish();
  if (!log.empty()) throw ConfigError(log.issues());
  return config;
}

TrainConfig LoadTrainConfig(const std::string& path, const std::vector<Override>& overrides) {
  return ParseTrainConfig(ReadConfigText(path), path, overrides);
}

std::vector<std::pair<std::string, std::string>> InputFiles(const TrainConfig& config) {
  std::vector<std::pair<std::string, std::string>> files{{"config", config.source}};
  for (auto& file : ModelInputFiles(config.plant, config.plant_key + " weights file"))
    files.push_back(std::move(file));
  return files;
}

nlohmann::json ToJson(const TrainConfig& c) {
  const auto& d = c.data;
  const auto& e = c.excitation;
  const auto& n = c.network;
  const auto& t = c.training;
  nlohmann::json observation = {{"type", c.observation.kind}};
  if (c.observation.kind == "expressions")
    observation = {{"expressions", c.observation.expressions}};
  return {
      {"plant", ToJson(c.plant)},
      {"observation", observation},
      {"excitation",
       {{"sinusoid_fraction", e.sinusoid_fraction},
        {"input_bound", e.input_bound},
        {"min_frequency", e.min_frequency},
        {"max_frequency", e.max_frequency}}},
      {"data",
       {{"trajectories", d.trajectories},
        {"steps", d.steps},
        {"validation_fraction", d.validation_fraction},
        {"seed", d.seed}}},
      {"network",
       {{"delay_steps", n.delay_steps},
        {"units", n.state_dim},
        {"visible", n.visible_dim},
        {"init_gain", n.gain}}},
      {"training",
       {{"epochs", t.epochs},
        {"batch_size", t.batch_size},
        {"learning_rate", t.learning_rate},
        {"final_learning_rate", t.final_learning_rate},
        {"beta1", t.beta1},
        {"beta2", t.beta2},
        {"epsilon", t.epsilon},
        {"gradient_clip", t.gradient_clip},
        {"keep", t.keep_best ? "best" : "last"},
        {"seed", t.seed},
        {"threads", c.threads_auto ? 0 : t.threads}}},
      {"output", {{"weights", c.weights_path}, {"timings", c.timings}}},
  };
}

TrainingPlant BuildTrainingPlant(const TrainConfig& config) {
  TrainingPlant plant;
  plant.model = config.plant;
  plant.dynamics = BuildDynamics(plant.model);
  plant.observation = BuildObservation(plant.model, config.observation);
  if (const std::string why = PlantRestHistory(plant.model, plant.rest_history); !why.empty())
    throw std::invalid_argument(why);
  return plant;
}

void CheckGeneratedData(const TrainConfig& config, const train::SplitDataset& data) {
  for (const auto* set : {&data.train, &data.validation}) {
    const std::string why = set->Validate();
    if (why.empty()) continue;
    std::string bounds;
    for (double b : config.excitation.input_bound)
      bounds += (bounds.empty() ? "" : ", ") + DescribeNumber(b);
    const std::string& key = config.plant_key;
    throw ConfigError(
        {{config.source, key + ".dt",
          "the generated " + std::string(set == &data.train ? "training" : "validation") +
              " data is not finite (" + why + "): the " + config.plant.type +
              "'s integration, its observation or its inputs overflow with " + key +
              ".dt = " + DescribeNumber(config.plant.dt) + ", input_bound = " + bounds +
              "; choose a smaller " + key + ".dt or input_bound"}});
  }
}

train::InitOptions InitialNetworkOptions(const TrainConfig& config, const TrainingPlant& plant) {
  train::InitOptions init = config.network;
  init.control_dim = plant.dynamics->control_dim();
  const double bound =
      *std::max_element(config.excitation.input_bound.begin(), config.excitation.input_bound.end());
  init.input_scale = bound > 0 ? bound : 1.0;
  init.seed = config.training.seed;
  return init;
}

}  // namespace ddpd::io
