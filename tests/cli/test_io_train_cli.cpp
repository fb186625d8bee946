// SPDX-License-Identifier: BSD-3-Clause
// ddpd train end to end and its config reader: the tiny config trains and writes a loadable
// weights file with its training record; runs are reproducible; a bad config is rejected with
// exit code 2, every problem reported with its position, and nothing written.

#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "ddpd/config/registry/model_types/pendulum.hpp"
#include "ddpd/config/train_config.hpp"
#include "ddpd/formats/rnn_weights_file.hpp"

namespace fs = std::filesystem;

namespace {

const std::string kSource = DDPD_SOURCE_DIR;
const std::string kTiny = kSource + "/configs/train_pendulum_tiny.yaml";

struct TempDir {
  fs::path path;
  TempDir() {
    path = fs::temp_directory_path() /
           ("ddpd_train_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
  static inline int counter = 0;
};

// Exit code of `ddpd ARGS`; stderr goes to err when given.
int Run(const std::string& args, const fs::path& err = "/dev/null") {
  const std::string command =
      std::string(DDPD_BINARY) + " " + args + " >/dev/null 2>" + err.string();
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string Read(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

void Write(const fs::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

int Count(const std::string& text, const std::string& what) {
  int count = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++count;
  return count;
}

}  // namespace

TEST_CASE("ddpd train on the tiny config writes a loadable weights file with its training record") {
  TempDir tmp;
  const fs::path out = tmp.path / "sub/model.json";  // the parent directory is created
  REQUIRE(Run("train " + kTiny + " -q -o " + out.string()) == 0);
  REQUIRE(fs::exists(out));
  const ddpd::io::RnnWeightsFile file = ddpd::io::LoadRnnWeightsFile(out.string());
  CHECK(file.weights.delay_steps == 2);
  CHECK(file.weights.state_dim == 8);
  CHECK(file.weights.visible_dim == 2);
  CHECK(file.weights.control_dim == 1);
  CHECK(file.observation_kind == "pendulum");
  CHECK(file.observation_scale == 0.9);
  CHECK(file.dt == 0.02);
  const auto& t = file.training;
  CHECK(t["epochs"] == 10);
  CHECK(t["config"]["network"]["units"] == 8);
  CHECK(t["config"]["output"]["weights"] == out.string());  // -o is what the record says
  CHECK(t["config"]["plant"]["type"] == "pendulum");        // the earlier pendulum: section
  CHECK(t["config"]["plant"]["mass"] == 0.1);               // defaults are filled in
  CHECK(t["config"]["observation"]["type"] == "pendulum");
  CHECK(t["config"]["excitation"]["input_bound"] == nlohmann::json::array({100.0}));
  CHECK(t["train_sequences"] == 48);
  CHECK(t["validation_sequences"] == 16);
  CHECK(t["validation_rmse"].get<double>() > 0);
  CHECK(t["validation_rmse"].get<double>() < 1.0);
  CHECK(t["history"]["train_loss"].size() == 10);
  CHECK(t["initial_window"]["blocks"] == 3);
  CHECK(t["seed"]["data"] == 1);
  // No temporary file is left beside the result.
  int files = 0;
  for (const auto& entry : fs::directory_iterator(out.parent_path()))
    files += entry.is_regular_file();
  CHECK(files == 1);

  SECTION("the same config and seed give the same weights; --set changes them") {
    const fs::path again = tmp.path / "again.json", other = tmp.path / "other.json";
    REQUIRE(Run("train " + kTiny + " -q -o " + again.string()) == 0);
    const auto b = ddpd::io::LoadRnnWeightsFile(again.string());
    for (int j = 0; j <= 2; ++j) CHECK(b.weights.lag_weights[j] == file.weights.lag_weights[j]);
    CHECK(b.weights.input_weight == file.weights.input_weight);
    REQUIRE(Run("train " + kTiny + " -q --set training.seed=2 --set training.epochs=3 -o " +
                other.string()) == 0);
    const auto c = ddpd::io::LoadRnnWeightsFile(other.string());
    CHECK(c.training["epochs"] == 3);
    CHECK(c.weights.input_weight != file.weights.input_weight);
  }
  SECTION("an existing weights file is replaced; any other file is not") {
    REQUIRE(Run("train " + kTiny + " -q --set training.epochs=2 -o " + out.string()) == 0);
    CHECK(ddpd::io::LoadRnnWeightsFile(out.string()).training["epochs"] == 2);
    const fs::path precious = tmp.path / "notes.json";
    Write(precious, "{\"mine\": true}\n");
    CHECK(Run("train " + kTiny + " -q -o " + precious.string()) == 2);
    CHECK(Read(precious) == "{\"mine\": true}\n");
    CHECK(Run("train " + kTiny + " -q -o " + tmp.path.string()) == 2);  // a directory
  }
}

TEST_CASE(
    "a bad train config exits 2, reports every problem with its position and writes nothing") {
  TempDir tmp;
  const fs::path config = tmp.path / "bad.yaml", out = tmp.path / "model.json",
                 err = tmp.path / "err.txt";
  Write(config,
        "data:\n"
        "  trajectories: many\n"        // 2: wrong type
        "  validation_fraction: 1.5\n"  // 3: out of range
        "network:\n"
        "  unitz: 8\n"  // 5: unknown key (did you mean units?)
        "training:\n"
        "  keep: worst\n"         // 7: not a choice
        "  learning_rate: 0\n");  // 8: must be > 0
  CHECK(Run("train " + config.string() + " -o " + out.string(), err) == 2);
  CHECK(!fs::exists(out));
  const std::string text = Read(err);
  INFO(text);
  CHECK(Count(text, config.string() + ":2:") == 1);
  CHECK(Count(text, config.string() + ":3:") == 1);
  CHECK(Count(text, config.string() + ":5:") == 1);
  CHECK(Count(text, config.string() + ":7:") == 1);
  CHECK(Count(text, config.string() + ":8:") == 1);
  CHECK(text.find("did you mean 'units'") != std::string::npos);
  CHECK(text.find("5 problems found") != std::string::npos);
  // A --set override is reported as the option that caused it; a missing file is exit 2.
  CHECK(Run("train " + kTiny + " --set network.units=1 -o " + out.string(), err) == 2);
  CHECK(Read(err).find("--set network.units=1") != std::string::npos);
  CHECK(!fs::exists(out));
  CHECK(Run("train " + (tmp.path / "missing.yaml").string() + " -o " + out.string()) == 2);
  CHECK(!fs::exists(out));
}

TEST_CASE("the train config reader fills in every default and knows the shipped configs") {
  const auto defaults = ddpd::io::ParseTrainConfig("", "empty.yaml");
  // Neither plant: nor pendulum: is the default pendulum, seen by its positions.
  REQUIRE(defaults.plant.As<ddpd::io::PendulumModelSpec>() != nullptr);
  CHECK(defaults.plant.As<ddpd::io::PendulumModelSpec>()->parameters.mass == 0.1);
  CHECK(defaults.plant.dt == 0.02);
  CHECK(defaults.observation.kind == "pendulum");
  CHECK(defaults.network.visible_dim == 2);
  CHECK(defaults.data.steps == 50);
  CHECK(defaults.excitation.input_bound == std::vector<double>{100});
  CHECK(defaults.network.delay_steps == 3);
  CHECK(defaults.network.state_dim == 32);
  CHECK(defaults.training.batch_size == 128);
  CHECK(defaults.training.keep_best);
  CHECK(defaults.weights_path == "out/empty.json");
  for (const char* name :
       {"train_pendulum.yaml", "train_pendulum_paper.yaml", "train_pendulum_tiny.yaml",
        "train_cartpole.yaml", "train_cartpole_paper.yaml"}) {
    INFO(name);
    CHECK_NOTHROW(ddpd::io::LoadTrainConfig(kSource + "/configs/" + name));
  }
  const auto paper = ddpd::io::LoadTrainConfig(kSource + "/configs/train_pendulum_paper.yaml");
  CHECK(paper.data.trajectories == 12500);
  CHECK(paper.network.delay_steps == 3);
  CHECK(paper.network.state_dim == 32);
  CHECK(paper.training.batch_size == 128);
  CHECK(paper.training.epochs == 1000);
  // A YAML syntax error is one issue with its position.
  try {
    ddpd::io::ParseTrainConfig("data: [1, 2\n", "broken.yaml");
    FAIL("no error");
  } catch (const ddpd::io::ConfigError& e) {
    REQUIRE(e.issues().size() == 1);
    CHECK(e.issues()[0].location.rfind("broken.yaml:", 0) == 0);
  }
}

TEST_CASE("a repeated key in the train config is an issue at its second occurrence") {
  try {
    ddpd::io::ParseTrainConfig("training:\n  epochs: 3\n  seed: 1\n  epochs: 4\n", "dup.yaml");
    FAIL("no error");
  } catch (const ddpd::io::ConfigError& e) {
    REQUIRE(e.issues().size() == 1);
    CHECK(e.issues()[0].key == "training.epochs");
    CHECK(e.issues()[0].location == "dup.yaml:4:3");
    CHECK(e.issues()[0].message == "duplicate key (first at line 2)");
  }
}

namespace {

// A tiny cart-pole training config (well under a second): observation given by `observation`.
std::string TinyCartPole(const std::string& observation, const std::string& plant_extra = "") {
  return "plant:\n  type: cartpole\n  position_scale: 0.25\n" + plant_extra + observation +
         "excitation:\n  input_bound: [10]\n  min_frequency: 0.5\n"
         "data: {trajectories: 24, steps: 15, validation_fraction: 0.25, seed: 3}\n"
         "network: {delay_steps: 3, units: 6}\n"
         "training: {epochs: 3, batch_size: 8, learning_rate: 0.005, seed: 2}\n";
}

}  // namespace

TEST_CASE(
    "ddpd train on the cart-pole: positions, the same map as expressions, the recorded plant") {
  TempDir tmp;
  const fs::path builtin = tmp.path / "builtin.yaml", expressions = tmp.path / "expressions.yaml";
  Write(builtin, TinyCartPole("observation: {type: cartpole_positions}\n"));
  Write(expressions,
        TinyCartPole("observation:\n  expressions: [0.25*x, 0.9*sin(theta), -0.9*cos(theta)]\n"));
  const fs::path a = tmp.path / "a.json", b = tmp.path / "b.json";
  REQUIRE(Run("train " + builtin.string() + " -q -o " + a.string()) == 0);
  REQUIRE(Run("train " + expressions.string() + " -q -o " + b.string()) == 0);
  const auto wa = ddpd::io::LoadRnnWeightsFile(a.string()),
             wb = ddpd::io::LoadRnnWeightsFile(b.string());
  CHECK(wa.weights.visible_dim == 3);
  CHECK(wa.observation_kind == "cartpole_positions");
  CHECK(wb.observation_kind == "expressions");
  CHECK(wa.observation_extra["plant"]["type"] == "cartpole");
  CHECK(wa.observation_extra["plant"]["position_scale"] == 0.25);
  CHECK(wa.training["initial_window"]["visible"] == nlohmann::json::array({0.0, 0.0, -0.9}));
  // The same map written both ways: the same data to the last bit (0.25*x, 0.9*sin and -0.9*cos
  // are the same double operations as the built-in map; -(0.9 cos) = (-0.9) cos exactly), so the
  // same weights.
  for (int j = 0; j <= 3; ++j) CHECK(wa.weights.lag_weights[j] == wb.weights.lag_weights[j]);
  CHECK(wa.weights.input_weight == wb.weights.input_weight);

  // The network as a model: at_rest is the observed rest, and simulate drives the recorded
  // cart-pole (n = 4) through the network's map with no simulation.plant keys.
  for (const fs::path& weights : {a, b}) {
    INFO(weights);
    const fs::path problem = tmp.path / "problem.yaml", solved = tmp.path / "solved",
                   simulated = tmp.path / "simulated";
    fs::remove_all(solved);
    fs::remove_all(simulated);
    Write(problem, "model: {type: rnn, weights: " + weights.string() +
                       "}\ninitial_state: at_rest\nhorizon: 10\ncost:\n  type: expression\n"
                       "  stage: \"x1^2 + 0.01*u1^2\"\n  terminal: \"(x3 - 0.9)^2\"\n"
                       "initial_controls: [1.0]\nsimulation: {samples: 1, feedback: {blocks: [0], "
                       "states: [1, 2, 3]}}\n");
    REQUIRE(Run("solve " + problem.string() + " -q -o " + solved.string()) == 0);
    const auto result = nlohmann::json::parse(Read(solved / "result.json"));
    const auto& x0 = result["trajectory"]["x"][0];
    CHECK(x0[0] == 0.0);
    CHECK(x0[2] == -0.9);  // -0.9 cos 0: the observed hanging pole
    CHECK(x0[3] == 0.0);   // hidden units 0
    REQUIRE(Run("simulate " + problem.string() + " -q --policy " +
                (solved / "result.json").string() + " -o " + simulated.string()) == 0);
    const std::string samples = Read(simulated / "samples.csv");
    CHECK(samples.rfind("sample,i,t,x1,x2,x3,x4,u1\n", 0) == 0);  // the cart-pole's four states
    CHECK(Count(samples, "\n") == 12);                            // header + steps 0..10
  }
}

TEST_CASE("the earlier pendulum: and data: keys give the same weights as plant: and excitation:") {
  TempDir tmp;
  const fs::path old_form = tmp.path / "old.yaml", new_form = tmp.path / "new.yaml";
  const std::string rest =
      "data: {trajectories: 24, steps: 10, validation_fraction: 0.25, seed: 1}\n"
      "network: {delay_steps: 2, units: 5}\ntraining: {epochs: 2, batch_size: 8, seed: 1}\n";
  Write(old_form, "pendulum: {mass: 0.2, dt: 0.02}\n" + rest.substr(0, rest.find('}')) +
                      ", input_bound: 50, min_frequency: 0.3}\n" +
                      rest.substr(rest.find('\n') + 1));
  Write(new_form,
        "plant: {type: pendulum, mass: 0.2, dt: 0.02}\nobservation: {type: pendulum_positions}\n"
        "excitation: {input_bound: [50], min_frequency: 0.3}\n" +
            rest);
  const fs::path a = tmp.path / "a.json", b = tmp.path / "b.json";
  REQUIRE(Run("train " + old_form.string() + " -q -o " + a.string()) == 0);
  REQUIRE(Run("train " + new_form.string() + " -q -o " + b.string()) == 0);
  const auto wa = ddpd::io::LoadRnnWeightsFile(a.string()),
             wb = ddpd::io::LoadRnnWeightsFile(b.string());
  for (int j = 0; j <= 2; ++j) CHECK(wa.weights.lag_weights[j] == wb.weights.lag_weights[j]);
  CHECK(wa.weights.input_bias == wb.weights.input_bias);
  CHECK(wa.training["config"]["plant"] == wb.training["config"]["plant"]);
  CHECK(wa.training["config"]["excitation"] == wb.training["config"]["excitation"]);
}
