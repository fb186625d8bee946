// SPDX-License-Identifier: BSD-3-Clause
// The delayed-RNN weights file (formats/rnn_weights_file.hpp) and the config keys of the pendulum
// experiment: a save/load round trip is bit-exact and atomic; every malformed file is rejected
// with a ConfigError naming the file and the JSON key at fault; model types rnn and pendulum
// and cost type pendulum_angle parse, resolve their defaults and build the right Problem; the
// shipped configs/pendulum_swingup.yaml swings the pendulum up.

#include <unistd.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>

#include "ddpd/config/problem_config.hpp"
#include "ddpd/config/registry/cost_types/pendulum_angle.hpp"
#include "ddpd/config/registry/model_types/pendulum.hpp"
#include "ddpd/config/registry/problem_builder.hpp"
#include "ddpd/formats/rnn_weights_file.hpp"
#include "ddpd/models/delayed_rnn.hpp"
#include "ddpd/models/pendulum_angle_cost.hpp"
#include "ddpd/models/pendulum_dynamics.hpp"
#include "ddpd/solver/solver.hpp"

using namespace ddpd;
using namespace ddpd::io;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr double kPi = 3.14159265358979323846;

// A scratch directory per process, removed at the end of each test.
struct TempDir {
  fs::path path =
      fs::temp_directory_path() / ("ddpd_rnn_weights_test_" + std::to_string(::getpid()));
  TempDir() {
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
  std::string File(const std::string& name) const { return (path / name).string(); }
};

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// Seeded weights whose doubles need all 17 digits (and a few awkward ones), so that a lossy
// number format could not pass the round trip.
RnnWeightsFile RandomWeightsFile(int n = 6, int visible = 2, int k = 3, int m = 1,
                                 uint32_t seed = 11) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> dist(-1.0, 1.0);
  auto matrix = [&](int rows, int cols) {
    Matrix a(rows, cols);
    for (int c = 0; c < cols; ++c)
      for (int r = 0; r < rows; ++r) a(r, c) = dist(rng);
    return a;
  };
  RnnWeightsFile file;
  RnnWeights& w = file.weights;
  w.delay_steps = k;
  w.state_dim = n;
  w.visible_dim = visible;
  w.control_dim = m;
  for (int j = 0; j <= k; ++j) {
    w.lag_weights.push_back(matrix(n, n));
    w.lag_biases.push_back(matrix(n, 1));
  }
  w.input_weight = matrix(n, m);
  w.input_bias = matrix(n, 1);
  w.lag_weights[0](0, 0) = 0.1;  // not exact in binary
  w.lag_weights[0](1, 0) = 1.0 / 3.0;
  w.lag_weights[k](n - 1, n - 2) = std::numeric_limits<double>::denorm_min();  // smallest subnormal
  w.lag_weights[k](n - 1, n - 1) = -0.0;  // the sign must survive
  w.input_bias[0] = 1e300;
  w.input_bias[n - 1] = -std::numeric_limits<double>::max();
  file.observation_kind = "pendulum";
  file.observation_scale = 0.9;
  file.dt = 0.02;
  file.observation_extra = {{"mass", 0.1}, {"length", 1.0}};
  file.training = {{"epochs", 3},
                   {"loss", 0.0123},
                   {"validation_rmse", 0.045},
                   {"seed", 7},
                   {"config", {{"hidden", 30}}}};
  return file;
}

bool BitEqual(const Matrix& a, const Matrix& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         std::memcmp(a.data(), b.data(), sizeof(double) * a.size()) == 0;
}

// The single issue of a rejected weights file.
ConfigIssue RejectionOf(const std::string& path) {
  try {
    LoadRnnWeightsFile(path);
  } catch (const ConfigError& e) {
    REQUIRE(e.issues().size() == 1);
    CHECK(std::string(e.what()).find(path) != std::string::npos);  // the message names the file
    return e.issues()[0];
  }
  FAIL("the file was accepted: " << path);
  return {};
}

std::vector<ConfigIssue> IssuesOf(const std::string& yaml) {
  try {
    ParseProblemConfig(yaml, "test.yaml");
  } catch (const ConfigError& e) {
    return e.issues();
  }
  return {};
}

bool AnyIssue(const std::vector<ConfigIssue>& issues, const std::string& key,
              const std::string& words) {
  for (const auto& issue : issues)
    if (issue.key == key && issue.message.find(words) != std::string::npos) return true;
  return false;
}

std::string Describe(const std::vector<ConfigIssue>& issues) {
  std::string text;
  for (const auto& issue : issues) text += issue.ToString() + "\n";
  return text;
}

}  // namespace

TEST_CASE("weights file: save then load gives back every double bit for bit") {
  const TempDir dir;
  const RnnWeightsFile original = RandomWeightsFile();
  const std::string path = dir.File("net.json");
  SaveRnnWeightsFile(path, original);
  const RnnWeightsFile loaded = LoadRnnWeightsFile(path);
  const RnnWeights &a = original.weights, &b = loaded.weights;
  CHECK(b.delay_steps == a.delay_steps);
  CHECK(b.state_dim == a.state_dim);
  CHECK(b.visible_dim == a.visible_dim);
  CHECK(b.control_dim == a.control_dim);
  REQUIRE(b.lag_weights.size() == a.lag_weights.size());
  for (size_t j = 0; j < a.lag_weights.size(); ++j) {
    CHECK(BitEqual(a.lag_weights[j], b.lag_weights[j]));
    CHECK(BitEqual(a.lag_biases[j], b.lag_biases[j]));
  }
  CHECK(BitEqual(a.input_weight, b.input_weight));
  CHECK(BitEqual(a.input_bias, b.input_bias));
  CHECK(std::signbit(b.lag_weights[3](5, 5)));  // the -0.0 above
  CHECK(loaded.observation_kind == "pendulum");
  CHECK(loaded.observation_scale == 0.9);
  CHECK(loaded.dt == 0.02);
  CHECK(loaded.observation_extra == original.observation_extra);
  CHECK(loaded.training == original.training);

  // Saving what was loaded reproduces the file byte for byte, and nothing is left beside it.
  const std::string again = dir.File("again.json");
  SaveRnnWeightsFile(again, loaded);
  CHECK(ReadText(again) == ReadText(path));
  CHECK(std::distance(fs::directory_iterator(dir.path), fs::directory_iterator()) == 2);
  // The text is the documented JSON: it parses, and the keys are there.
  const json parsed = json::parse(ReadText(path));
  CHECK(parsed["format"] == "ddpd-delayed-rnn");
  CHECK(parsed["version"] == 1);
  CHECK(parsed["lag_weights"].size() == 4);
  CHECK(parsed["observation"]["kind"] == "pendulum");
}

TEST_CASE("weights file: saving replaces a file atomically and refuses invalid contents") {
  const TempDir dir;
  const std::string path = dir.File("net.json");
  SaveRnnWeightsFile(path, RandomWeightsFile(6, 2, 3, 1, 1));
  SaveRnnWeightsFile(path, RandomWeightsFile(4, 2, 1, 1, 2));  // over an existing file
  CHECK(LoadRnnWeightsFile(path).weights.state_dim == 4);
  const std::string before = ReadText(path);

  RnnWeightsFile bad = RandomWeightsFile();
  bad.weights.lag_weights[1](0, 0) = NAN;  // JSON cannot hold it
  CHECK_THROWS_AS(SaveRnnWeightsFile(path, bad), std::invalid_argument);
  bad = RandomWeightsFile(6, 3, 3, 1);  // a pendulum observation has 2 visible coordinates
  CHECK_THROWS_AS(SaveRnnWeightsFile(path, bad), std::invalid_argument);
  bad = RandomWeightsFile();
  bad.observation_extra["kind"] = "other";  // would collide with observation.kind
  CHECK_THROWS_AS(SaveRnnWeightsFile(path, bad), std::invalid_argument);
  CHECK(ReadText(path) == before);  // untouched by the refused saves
  CHECK(std::distance(fs::directory_iterator(dir.path), fs::directory_iterator()) == 1);
  CHECK_THROWS_AS(SaveRnnWeightsFile(dir.File("no/such/dir/net.json"), RandomWeightsFile()),
                  std::runtime_error);
}

TEST_CASE("weights file: every malformed file is rejected, naming the key and what is wrong") {
  const TempDir dir;
  const json valid = RnnWeightsToJson(RandomWeightsFile());  // k = 3, n = 6, m = 1
  struct Case {
    std::string name;
    std::string text;
    std::string key;    // the key the issue must name
    std::string words;  // and words its message must contain
  };
  auto with = [&](const std::function<void(json&)>& change) {
    json copy = valid;
    change(copy);
    return copy.dump(1);
  };
  // A marker number replaced in the text, for what the JSON library cannot write itself.
  auto replacing = [&](const std::function<void(json&)>& plant, const std::string& literal) {
    std::string text = with(plant);
    const auto at = text.find("12345.678");
    REQUIRE(at != std::string::npos);
    return text.replace(at, 9, literal);
  };
  const std::string full = valid.dump(1);
  const std::vector<Case> cases = {
      {"not JSON", "this is not json", "", "not valid JSON"},
      {"empty", "  \n", "", "empty"},
      {"truncated", full.substr(0, full.size() / 2), "", "not valid JSON"},
      {"a list, not an object", "[1, 2, 3]", "", "expected a JSON object"},
      {"wrong format name", with([](json& j) { j["format"] = "ddpd-policy"; }), "format",
       "ddpd-delayed-rnn"},
      {"wrong version", with([](json& j) { j["version"] = 2; }), "version", "found the number 2"},
      {"missing key", with([](json& j) { j.erase("input_bias"); }), "input_bias", "missing"},
      {"unknown key", with([](json& j) { j["lag_weight"] = 1; }), "lag_weight",
       "did you mean 'lag_weights'"},
      {"wrong type", with([](json& j) { j["state_dim"] = "6"; }), "state_dim",
       "expected an integer"},
      {"non-integer size", with([](json& j) { j["control_dim"] = 1.5; }), "control_dim",
       "expected an integer"},
      {"visible_dim above state_dim", with([](json& j) { j["visible_dim"] = 7; }), "visible_dim",
       "1..6"},
      {"wrong activation", with([](json& j) { j["activation"] = "relu"; }), "activation", "tanh"},
      {"wrong delay count", with([](json& j) { j["delay_steps"] = 4; }), "lag_weights", "k+1 = 5"},
      {"too few biases", with([](json& j) { j["lag_biases"].erase(0); }), "lag_biases", "k+1 = 4"},
      {"wrong shape (row)", with([](json& j) { j["lag_weights"][2][5].erase(0); }),
       "lag_weights[2][5]", "list of 6 numbers"},
      {"wrong shape (rows)", with([](json& j) { j["input_weight"].erase(1); }), "input_weight",
       "6 x 1"},
      {"NaN as a string", with([](json& j) { j["lag_weights"][1][0][3] = "NaN"; }),
       "lag_weights[1][0][3]", "finite number, found the string \"NaN\""},
      {"null (how JSON writers spell NaN)", with([](json& j) { j["lag_biases"][2][1] = nullptr; }),
       "lag_biases[2][1]", "finite number, found null"},
      {"a number that overflows a double",
       replacing([](json& j) { j["input_bias"][4] = 12345.678; }, "1e999"), "input_bias[4]",
       "overflow"},
      {"observation without kind", with([](json& j) { j["observation"].erase("kind"); }),
       "observation.kind", "missing"},
      {"observation of an unknown kind",
       with([](json& j) { j["observation"]["kind"] = "cartpole"; }), "observation.kind",
       "expected one of \"pendulum\", \"cartpole_positions\", \"expressions\", \"state\", "
       "\"none\""},
      {"cart-pole observation without its plant", with([](json& j) {
         j["observation"] = {{"kind", "cartpole_positions"}};
       }),
       "observation.plant", "missing required key"},
      {"expressions observation of the wrong length", with([](json& j) {
         j["observation"] = {{"kind", "expressions"},
                             {"plant", {{"type", "pendulum"}}},
                             {"expressions", {"theta"}}};
       }),
       "observation.expressions", "expected a list of visible_dim = 2 expressions"},
      {"pendulum scale not positive", with([](json& j) { j["observation"]["scale"] = -0.9; }),
       "observation.scale", "> 0"},
      {"negative dt", with([](json& j) { j["dt"] = -0.02; }), "dt", "> 0"},
      {"training not an object", with([](json& j) { j["training"] = "none"; }), "training",
       "object"},
  };
  for (const Case& c : cases) {
    INFO("case: " << c.name);
    const std::string path = dir.File("bad.json");
    WriteText(path, c.text);
    const ConfigIssue issue = RejectionOf(path);
    INFO("issue: " << issue.ToString());
    // The file, then where in it (formats/json_reader.hpp): a key that is present, or a syntax
    // error, at LINE:COLUMN; a missing top-level key at its enclosing object, the file.
    if (c.name == "missing key" || c.name == "empty" || c.name == "a list, not an object")
      CHECK(issue.location == path);
    else
      CHECK_THAT(issue.location, Catch::Matches(path + ":[0-9]+:[0-9]+"));
    if (c.name == "truncated")
      CHECK(!issue.key.empty());  // where the file stops, somewhere inside a list
    else
      CHECK(issue.key == c.key);
    CHECK(issue.message.find(c.words) != std::string::npos);
  }
  const ConfigIssue missing = RejectionOf(dir.File("does_not_exist.json"));
  CHECK(missing.message.find("cannot open") != std::string::npos);
}

TEST_CASE("config: model type rnn reads the weights file, starts at rest and builds the network") {
  const TempDir dir;
  RnnWeightsFile file = RandomWeightsFile();  // k = 3, n = 6, m = 1, dt 0.02, scale 0.9
  const std::string weights = dir.File("net.json");
  SaveRnnWeightsFile(weights, file);
  const std::string base = "model:\n  type: rnn\n  weights: " + weights +
                           "\nhorizon: 50\ncost:\n  type: pendulum_angle\n";

  SECTION("defaults: at rest, dt from the file, the angle from the visible states") {
    const ProblemConfig c = ParseProblemConfig(base, "test.yaml");
    CHECK(c.model.type == "rnn");
    CHECK(c.model.delay_steps == 3);
    CHECK(c.model.state_dim == 6);
    CHECK(c.model.control_dim == 1);
    CHECK(c.model.dt == 0.02);
    CHECK(c.model.delay == Approx(0.06));  // 3 * 0.02, rounded once: Approx's default 1e-5 is ample
    REQUIRE(c.initial_history.rows() == 6);
    REQUIRE(c.initial_history.cols() == 4);
    for (int j = 0; j < 4; ++j) {  // [visible rest; hidden 0] in every block
      CHECK(c.initial_history(0, j) ==
            Approx(0.0).margin(1e-16));  // 0.9 sin 0: zero up to its sign
      CHECK(c.initial_history(1, j) == -0.9);
      CHECK(c.initial_history.col(j).tail(4).isZero(0.0));
    }
    CHECK(c.cost.type == "pendulum_angle");
    CHECK(c.cost.As<PendulumAngleCostSpec>()->angle_weight == 1.0);
    CHECK(c.cost.As<PendulumAngleCostSpec>()->control_weight == 0.0008);
    CHECK(c.cost.As<PendulumAngleCostSpec>()->terminal_weight == 0.0);
    CHECK(c.cost.As<PendulumAngleCostSpec>()->target_angle == kPi);
    const json resolved = ToJson(c);
    CHECK(resolved["model"]["weights"] == weights);
    CHECK(ProblemJson(c)["observation"]["scale"] == 0.9);  // derived: not a key of the config
    CHECK_FALSE(resolved["model"].contains("observation"));
    CHECK(resolved["cost"]["type"] == "pendulum_angle");
    CHECK(resolved["cost"]["angle_from"] == "visible");

    const Problem problem = BuildProblem(c);
    CHECK(problem.Validate().empty());
    const auto* network = dynamic_cast<const DelayedRnnDynamics*>(problem.dynamics.get());
    REQUIRE(network != nullptr);
    CHECK(BitEqual(network->weights().lag_weights[2], file.weights.lag_weights[2]));
    const auto* stage = dynamic_cast<const PendulumAngleCost*>(problem.stage_cost.get());
    REQUIRE(stage != nullptr);
    CHECK(stage->source() == AngleSource::kVisible);
    CHECK(problem.time_step == 0.02);
  }
  SECTION("initial_state: at_rest is the same window; dt and a matching delay may be given") {
    const ProblemConfig rest = ParseProblemConfig(base, "test.yaml");
    const std::string yaml = "model:\n  type: rnn\n  weights: " + weights +
                             "\n  dt: 0.05\n  delay: 0.15\ninitial_state: at_rest\nhorizon: 50\n"
                             "cost:\n  type: pendulum_angle\n  terminal_weight: 10\n";
    const ProblemConfig c = ParseProblemConfig(yaml, "test.yaml");
    CHECK(c.initial_history == rest.initial_history);
    CHECK(c.model.dt == 0.05);
    CHECK(c.cost.As<PendulumAngleCostSpec>()->terminal_weight == 10.0);
  }
  SECTION("an explicit state or history of n numbers, and the quadratic cost, work too") {
    const std::string yaml =
        "model:\n  type: rnn\n  weights: " + weights +
        "\ninitial_state: [0, -0.9, 0, 0, 0, 0.1]\nhorizon: 5\n"
        "cost: {state_weight: 1, control_weight: 0.1, terminal_weight: 0, window: current}\n";
    const ProblemConfig c = ParseProblemConfig(yaml, "test.yaml");
    CHECK(c.initial_history(5, 3) == 0.1);
    CHECK(c.cost.type == "quadratic");
    CHECK(BuildProblem(c).Validate().empty());
  }
  SECTION("a delay that contradicts the file, a broken file, a wrong angle source are errors") {
    auto issues = IssuesOf("model:\n  type: rnn\n  weights: " + weights +
                           "\n  delay: 0.04\nhorizon: 5\n"
                           "cost: {type: pendulum_angle}\n");
    INFO(Describe(issues));
    CHECK(AnyIssue(issues, "model.delay", "k = 3"));

    WriteText(dir.File("broken.json"), "{\"format\": \"ddpd-delayed-rnn\", \"version\": 1");
    issues = IssuesOf("model: {type: rnn, weights: " + dir.File("broken.json") +
                      "}\nhorizon: 5\n"
                      "cost: {type: pendulum_angle}\n");
    INFO(Describe(issues));
    CHECK(AnyIssue(issues, "model.weights", "not valid JSON"));

    issues = IssuesOf(base + "  angle_from: state\n");
    INFO(Describe(issues));
    CHECK(AnyIssue(issues, "cost.angle_from", "use angle_from: visible"));

    issues = IssuesOf("model: {type: rnn}\nhorizon: 5\ncost: {type: pendulum_angle}\n");
    CHECK(AnyIssue(issues, "model.weights", "missing required key"));
  }
  SECTION("a network without a pendulum observation has no at-rest window") {
    file.observation_kind = "none";
    file.observation_extra = json::object();
    const std::string plain = dir.File("plain.json");
    SaveRnnWeightsFile(plain, file);
    const auto issues = IssuesOf("model: {type: rnn, weights: " + plain +
                                 "}\nhorizon: 5\n"
                                 "cost: {type: pendulum_angle}\n");
    INFO(Describe(issues));
    CHECK(AnyIssue(issues, "initial_state", "no at-rest window"));
  }
}

TEST_CASE("config: model type pendulum and cost type pendulum_angle") {
  SECTION("defaults are the paper authors' pendulum; the angle is read from the state") {
    const ProblemConfig c = ParseProblemConfig(
        "model: {type: pendulum}\ninitial_state: at_rest\nhorizon: 50\ncost: {type: "
        "pendulum_angle}\n",
        "test.yaml");
    const PendulumParameters& p = c.model.As<PendulumModelSpec>()->parameters;
    CHECK(p.mass == 0.1);
    CHECK(p.length == 1.0);
    CHECK(p.damping == 0.01);
    CHECK(p.gravity == 9.8);
    CHECK(p.dt == 0.02);
    CHECK(p.substeps == 1);
    CHECK(p.observation_scale == 0.9);
    CHECK(c.model.dt == 0.02);
    CHECK(c.model.delay_steps == 0);
    CHECK(c.initial_history == Matrix::Zero(2, 1));
    CHECK(ToJson(c)["cost"]["angle_from"] == "state");
    const Problem problem = BuildProblem(c);
    CHECK(problem.Validate().empty());
    CHECK(dynamic_cast<const PendulumDynamics*>(problem.dynamics.get()) != nullptr);
    const auto* stage = dynamic_cast<const PendulumAngleCost*>(problem.stage_cost.get());
    REQUIRE(stage != nullptr);
    CHECK(stage->source() == AngleSource::kState);
  }
  SECTION("every parameter can be set") {
    const ProblemConfig c = ParseProblemConfig(
        "model: {type: pendulum, mass: 0.2, length: 0.5, damping: 0, gravity: 9.81, dt: 0.01, "
        "substeps: 3, observation_scale: 0.8}\ninitial_state: [0.1, 0]\nhorizon: 10\n"
        "cost: {type: pendulum_angle, angle_weight: 2, control_weight: 0.01, terminal_weight: 5, "
        "target_angle: 3.0, angle_from: state}\n",
        "test.yaml");
    const PendulumParameters& p = c.model.As<PendulumModelSpec>()->parameters;
    CHECK(p.mass == 0.2);
    CHECK(p.length == 0.5);
    CHECK(p.damping == 0.0);
    CHECK(p.gravity == 9.81);
    CHECK(p.dt == 0.01);
    CHECK(p.substeps == 3);
    CHECK(p.observation_scale == 0.8);
    CHECK(c.cost.As<PendulumAngleCostSpec>()->angle_weight == 2.0);
    CHECK(c.cost.As<PendulumAngleCostSpec>()->control_weight == 0.01);
    CHECK(c.cost.As<PendulumAngleCostSpec>()->terminal_weight == 5.0);
    CHECK(c.cost.As<PendulumAngleCostSpec>()->target_angle == 3.0);
    const json model = ToJson(c)["model"];
    CHECK(model["substeps"] == 3);
    CHECK(model["mass"] == 0.2);
  }
  SECTION("bad values and keys are reported against their keys") {
    const auto issues = IssuesOf(
        "model: {type: pendulum, mass: 0, substeps: 0, damping: -1, delay: 0.1, lenght: 1}\n"
        "initial_state: [0, 0]\nhorizon: 5\n"
        "cost: {type: pendulum_angle, angle_weight: -1, angle_from: visible, state_weight: 1}\n");
    INFO(Describe(issues));
    CHECK(AnyIssue(issues, "model.mass", "> 0"));
    CHECK(AnyIssue(issues, "model.substeps", "1..100000"));
    CHECK(AnyIssue(issues, "model.damping", ">= 0"));
    CHECK(AnyIssue(issues, "model.delay", "no delay"));
    CHECK(AnyIssue(issues, "model.lenght", "did you mean 'length'"));
    CHECK(AnyIssue(issues, "cost.angle_weight", ">= 0"));
    CHECK(AnyIssue(issues, "cost.angle_from", "use angle_from: state"));
    CHECK(AnyIssue(issues, "cost.state_weight", "unknown key"));
  }
  SECTION(
      "a misspelt cost type is an error with a suggestion; at_rest needs a model that has one") {
    auto issues = IssuesOf(
        "model: {type: pendulum}\ninitial_state: [0, 0]\nhorizon: 5\n"
        "cost: {type: pendulum_angel}\n");
    INFO(Describe(issues));
    CHECK(AnyIssue(issues, "cost.type", "did you mean 'pendulum_angle'"));
    issues = IssuesOf(
        "model: {type: cstr, dt: 0.05, delay: 0}\ninitial_state: at_rest\nhorizon: 5\n"
        "cost: {state_weight: 1, control_weight: 1, terminal_weight: 1}\n");
    INFO(Describe(issues));
    CHECK(AnyIssue(issues, "initial_state", "rnn, pendulum and cartpole"));
  }
  SECTION("an existing quadratic config may now say type: quadratic") {
    const ProblemConfig c = ParseProblemConfig(
        "model: {type: cstr, dt: 0.05, delay: 0.1}\ninitial_state: [0.15, -0.03, 0.1, 0]\nhorizon: "
        "5\n"
        "cost: {type: quadratic, state_weight: 1, control_weight: 0.1, terminal_weight: 1}\n",
        "test.yaml");
    CHECK(c.cost.type == "quadratic");
    CHECK(!ToJson(c)["cost"].contains("type"));  // result.json keeps its old form
  }
}

TEST_CASE("config: a pendulum plant under a network problem reads its own angle") {
  const TempDir dir;
  const std::string weights = dir.File("net.json");
  SaveRnnWeightsFile(weights, RandomWeightsFile());
  const ProblemConfig c =
      ParseProblemConfig("model: {type: rnn, weights: " + weights +
                             "}\nhorizon: 50\ncost: {type: pendulum_angle}\n"
                             "simulation:\n  plant:\n    model: {type: pendulum, substeps: 2}\n    "
                             "initial_state: at_rest\n",
                         "test.yaml");
  CHECK(c.simulation.plant_history == Matrix::Zero(2, 1));
  const Problem plant = BuildPlant(c);
  CHECK(plant.Validate().empty());
  CHECK(dynamic_cast<const PendulumDynamics*>(plant.dynamics.get()) != nullptr);
  const auto* cost = dynamic_cast<const PendulumAngleCost*>(plant.stage_cost.get());
  REQUIRE(cost != nullptr);
  CHECK(cost->source() == AngleSource::kState);
  // Kept in a named Problem: the cost belongs to it (a temporary would leave the pointer dangling).
  const Problem problem = BuildProblem(c);
  const auto* problem_cost = dynamic_cast<const PendulumAngleCost*>(problem.stage_cost.get());
  REQUIRE(problem_cost != nullptr);
  CHECK(problem_cost->source() == AngleSource::kVisible);
}

TEST_CASE("configs/pendulum_swingup.yaml: classic DDP swings the true pendulum up") {
  const ProblemConfig c =
      LoadProblemConfig(std::string(DDPD_SOURCE_DIR) + "/configs/pendulum_swingup.yaml");
  CHECK(c.model.type == "pendulum");
  CHECK(c.horizon == 50);
  CHECK(c.model.dt == 0.02);
  const Problem problem = BuildProblem(c);
  Solver solver(problem, c.solver);
  const SolveSummary summary = solver.Solve(BuildInitialControls(c));
  INFO(summary.Message() << ", J = " << summary.final_cost);
  REQUIRE(summary.status == SolverStatus::kConverged);
  const double theta = solver.trajectory().states(0, problem.horizon);
  const double error = std::abs(std::remainder(theta - kPi, 2 * kPi));
  INFO("final theta " << theta << ", error " << error * 180 / kPi << " degrees");
  CHECK(error < 5 * kPi / 180);  // measured 2.9 degrees
  // Measured J = 38.9633854241276: 1e-6 relative fails only if the problem or its solution changed.
  CHECK(summary.final_cost == Approx(38.9633854241276).epsilon(1e-6));
}

// Found by reading rnn_weights_file.cpp for tests/fuzz/fuzz_weights.cpp (confirmed with its
// harness: a 60 kB file of empty rows declaring state_dim = 20000 allocated 3.2 GB). A matrix
// was allocated at its declared n x n before its rows were checked; with state_dim = 100000 that
// is an 80 GB request, which fails (std::bad_alloc, exit 1) wherever memory is not overcommitted
// without limit. Now the rows are checked first and the file is a clean input error.
TEST_CASE(
    "weights file: a declared state_dim is checked against the rows present before allocating") {
  const int n = 100000;
  std::string rows;
  for (int r = 0; r < n; ++r) rows += r ? ",[]" : "[]";
  const std::string text =
      "{\"format\": \"ddpd-delayed-rnn\", \"version\": 1, \"delay_steps\": 0, \"state_dim\": " +
      std::to_string(n) +
      ", \"visible_dim\": 1, \"control_dim\": 1, \"activation\": \"tanh\", \"lag_weights\": [[" +
      rows +
      "]], \"lag_biases\": [[]], \"input_weight\": [], \"input_bias\": [], \"observation\": "
      "{\"kind\": \"none\"},"
      " \"training\": {}}";
  std::string key, message;
  try {
    ParseRnnWeightsText(text, "w.json");
  } catch (const ConfigError& e) {
    REQUIRE(e.issues().size() == 1);
    key = e.issues()[0].key;
    message = e.issues()[0].message;
    CHECK(e.issues()[0].location == "w.json:1:160");  // the first of the empty rows
  }
  CHECK(key == "lag_weights[0][0]");
  CHECK(message == "expected a list of 100000 numbers, found a list of 0 entries");
}
