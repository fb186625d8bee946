#include "ddpd/io/train_config.hpp"

#include "ddpd/io/config_document.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "ddpd/io/yaml_reader.hpp"

namespace ddpd::io {
namespace {

std::string Fmt(double v) {
  std::ostringstream out;
  out.precision(12);
  out << v;
  return out.str();
}

// A number with a range; logs against the key's node and returns fallback when absent or bad.
// lo/hi bound the value (open when *_open), "inf" for none.
double NumberIn(MapReader& map, const std::string& key, double fallback, double lo, bool lo_open,
                double hi = std::numeric_limits<double>::infinity(), bool hi_open = false) {
  const auto value = map.Number(key, false);
  if (!value) return fallback;
  const bool low_ok = lo_open ? *value > lo : *value >= lo;
  const bool high_ok = std::isinf(hi) || (hi_open ? *value < hi : *value <= hi);
  if (low_ok && high_ok) return *value;
  std::string range;
  if (std::isinf(hi))
    range = std::string(lo_open ? "> " : ">= ") + Fmt(lo);
  else
    range = std::string("in ") + (lo_open ? "(" : "[") + Fmt(lo) + ", " + Fmt(hi) + (hi_open ? ")" : "]");
  map.log().Add(map.Get(key), map.PathOf(key), "expected a number " + range + ", found " + Fmt(*value));
  return fallback;
}

long long IntegerIn(MapReader& map, const std::string& key, long long fallback, long long lo, long long hi,
                    const std::string& note = "") {
  const auto value = map.Integer(key, false);
  if (!value) return fallback;
  if (*value >= lo && *value <= hi) return *value;
  map.log().Add(map.Get(key), map.PathOf(key),
                "expected an integer in " + std::to_string(lo) + ".." + std::to_string(hi) + note +
                    ", found " + std::to_string(*value));
  return fallback;
}

void ReadPendulum(MapReader& map, PendulumParameters& p) {
  p.mass = NumberIn(map, "mass", p.mass, 0, true);
  p.length = NumberIn(map, "length", p.length, 0, true);
  p.damping = NumberIn(map, "damping", p.damping, 0, false);
  p.gravity = NumberIn(map, "gravity", p.gravity, 0, false);
  p.dt = NumberIn(map, "dt", p.dt, 0, true);
  p.substeps = static_cast<int>(IntegerIn(map, "substeps", p.substeps, 1, 100000));
  p.observation_scale = NumberIn(map, "observation_scale", p.observation_scale, 0, true, 1, true);
  map.Finish();
}

void ReadData(MapReader& map, train::PendulumDataOptions& d) {
  d.trajectories = static_cast<int>(IntegerIn(map, "trajectories", d.trajectories, 1, 10'000'000));
  d.steps = static_cast<int>(IntegerIn(map, "steps", d.steps, 1, 100'000));
  d.input_bound = NumberIn(map, "input_bound", d.input_bound, 0, false);
  d.sinusoid_fraction = NumberIn(map, "sinusoid_fraction", d.sinusoid_fraction, 0, false, 1, false);
  d.min_frequency = NumberIn(map, "min_frequency", d.min_frequency, 0, false);
  d.max_frequency = NumberIn(map, "max_frequency", d.max_frequency, 0, false);
  if (d.max_frequency < d.min_frequency)
    map.log().Add(map.Has("max_frequency") ? map.Get("max_frequency") : map.Get("min_frequency"),
                  map.PathOf(map.Has("max_frequency") ? "max_frequency" : "min_frequency"),
                  "expected min_frequency <= max_frequency, found " + Fmt(d.min_frequency) + " > " +
                      Fmt(d.max_frequency));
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
  ReadPendulum(pendulum, config.pendulum);
  MapReader data = root.Map("data");
  ReadData(data, config.data);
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
  const auto& p = c.pendulum;
  const auto& d = c.data;
  const auto& n = c.network;
  const auto& t = c.training;
  return {
      {"pendulum",
       {{"mass", p.mass}, {"length", p.length}, {"damping", p.damping}, {"gravity", p.gravity},
        {"dt", p.dt}, {"substeps", p.substeps}, {"observation_scale", p.observation_scale}}},
      {"data",
       {{"trajectories", d.trajectories}, {"steps", d.steps}, {"input_bound", d.input_bound},
        {"sinusoid_fraction", d.sinusoid_fraction}, {"min_frequency", d.min_frequency},
        {"max_frequency", d.max_frequency}, {"validation_fraction", d.validation_fraction}, {"seed", d.seed}}},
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

void CheckGeneratedData(const TrainConfig& config, const train::PendulumDataset& data) {
  for (const auto* set : {&data.train, &data.validation}) {
    const std::string why = set->Validate();
    if (why.empty()) continue;
    const auto& p = config.pendulum;
    throw ConfigError({{config.source, "pendulum.dt",
                        "the generated " + std::string(set == &data.train ? "training" : "validation") +
                            " data is not finite (" + why + "): the pendulum's integration or its inputs " +
                            "overflow with pendulum.dt = " + Fmt(p.dt) + ", pendulum.substeps = " +
                            std::to_string(p.substeps) + ", data.input_bound = " + Fmt(config.data.input_bound) +
                            "; choose a smaller pendulum.dt or data.input_bound"}});
  }
}

train::InitOptions InitialNetworkOptions(const TrainConfig& config) {
  train::InitOptions init;
  init.delay_steps = config.network.delay_steps;
  init.state_dim = config.network.units;
  init.visible_dim = config.network.visible;
  init.control_dim = 1;
  init.gain = config.network.init_gain;
  init.input_scale = config.data.input_bound > 0 ? config.data.input_bound : 1.0;
  init.seed = config.training.seed;
  return init;
}

}  // namespace ddpd::io
