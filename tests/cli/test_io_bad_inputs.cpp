// SPDX-License-Identifier: BSD-3-Clause
// Table of bad inputs run through the ddpd binary: every case must exit with code 2, name the
// offending key path (or file) on stderr, and leave the output location untouched: no output
// directory or weights file, and nothing staged beside it (.NAME.partial-PID, .NAME.tmp-PID).

#include <algorithm>
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>
#include <regex>
#include <string>
#include <vector>

#include "cli_runner.hpp"

namespace fs = std::filesystem;

namespace {

// A small valid problem (solves in milliseconds); every case breaks one thing in it.
const std::string kBase = R"(model:
  type: cstr
  dt: 0.05
  delay: 0.1
initial_state: [0.15, -0.03, 0.1, 0.0]
horizon: 20
cost:
  state_weight: 1
  control_weight: [0.1, 0.2]
  terminal_weight: [1, 1, 1, 1]
solver:
  max_iterations: 3
)";

// A small valid ode model; every expression case breaks one thing in it.
const std::string kOde = R"(model:
  type: ode
  dt: 0.1
  states: [x, v]
  controls: [u]
  parameters: {a: 2.0, tau: 0.3}
  equations:
    x: v
    v: -a*delay(x, tau) + u
initial_state: [1, 0]
horizon: 20
cost:
  state_weight: 1
  control_weight: 0.1
  terminal_weight: 1
solver:
  max_iterations: 3
)";
const std::string kQuadraticCost =
    "  state_weight: 1\n  control_weight: 0.1\n  terminal_weight: 1\n";
const std::string kQuadraticCostInline = "{state_weight: 1, control_weight: 1, terminal_weight: 1}";

std::string Sub(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  REQUIRE(at != std::string::npos);
  return text.replace(at, from.size(), to);
}

std::string SubAll(std::string text, const std::string& from, const std::string& to) {
  for (auto at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size()))
    text.replace(at, from.size(), to);
  return text;
}

// A linear model whose A is a 10000 x 10000 matrix of aliases of one row: 50 KB of text.
std::string AliasBomb() {
  std::string row = "[1";
  for (int c = 1; c < 10000; ++c) row += ",1";
  row += "]";
  std::string rows = "&r " + row;
  for (int r = 1; r < 10000; ++r) rows += ",*r";
  return "model:\n  type: linear\n  A: [[" + rows +
         "]]\n  B: [[1]]\ninitial_state: [1]\nhorizon: 5\n"
         "cost: {state_weight: 1, control_weight: 1, terminal_weight: 1}\n";
}

// A discrete model of `states` states x0.. (x_{i+1} = x), `controls` controls u0.. and
// `parameters` parameters p0.. = 1, with equation x0 replaced by first if given: a huge model in
// a few hundred KB of text.
std::string HugeModel(int states, int controls, int parameters, const std::string& cost,
                      const std::string& first = "") {
  const auto names = [](const std::string& prefix, int count) {
    std::string text;
    for (int i = 0; i < count; ++i) text += (i ? ", " : "") + prefix + std::to_string(i);
    return text;
  };
  std::string text = "model:\n  type: discrete\n  states: [" + names("x", states) +
                     "]\n  controls: [" + names("u", controls) + "]\n";
  if (parameters > 0) {
    text += "  parameters: {";
    for (int i = 0; i < parameters; ++i) text += (i ? ", p" : "p") + std::to_string(i) + ": 1";
    text += "}\n";
  }
  text += "  equations:\n";
  for (int i = 0; i < states; ++i)
    text += "    x" + std::to_string(i) + ": " +
            (i == 0 && !first.empty() ? first : "x" + std::to_string(i)) + "\n";
  std::string zeros = "0";
  for (int i = 1; i < states; ++i) zeros += ", 0";
  return text + "initial_state: [" + zeros + "]\nhorizon: 2\ncost: " + cost + "\n";
}

// open repeated depth times around inner, then close as many times.
std::string Nested(const std::string& open, const std::string& close, int depth,
                   const std::string& inner = "") {
  std::string text;
  text.reserve((open.size() + close.size()) * static_cast<std::size_t>(depth) + inner.size());
  for (int i = 0; i < depth; ++i) text += open;
  text += inner;
  for (int i = 0; i < depth; ++i) text += close;
  return text;
}

struct BadCase {
  std::string name;
  std::string command;   // solve | simulate | train
  std::string yaml;      // the config; @IN@ is the directory of the case's input files;
                         // "@DIR@" alone: pass that directory as the config
  std::string args;      // extra arguments (@IN@ and @POLICY@ replaced)
  std::string expected;  // must appear on stderr: usually "key.path: what"
  std::vector<std::pair<std::string, std::string>> inputs = {};  // files written into @IN@
  std::string pattern = "";  // if given, stderr must also contain a match of this regex
};

// 1-based line of byte offset in text.
int LineOf(const std::string& text, std::size_t offset) {
  return 1 +
         static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(offset), '\n'));
}

// Policies of other problems, solved by the binary itself on first use.
struct Policies {
  cli::TempDir dir;
  std::string good, wrong_n, wrong_m, short_horizon;
  // The good policy pretty-printed, with a repeated problem.horizon; its expected message.
  std::string duplicate, duplicate_message;
  // The good policy with step 5 missing a gain block.
  std::string missing_block;
  Policies() {
    const std::string cfg = (dir.path / "c.yaml").string();
    auto solve = [&](const std::string& yaml, const std::string& name) {
      cli::Write(cfg, yaml);
      const std::string out = (dir.path / name).string();
      // max_iterations: 3 may end at the iteration limit: exit 5, the result is written.
      const int code = cli::Run("solve " + cfg + " -q -o " + out);
      REQUIRE((code == 0 || code == 5));
      return out + "/result.json";
    };
    good = solve(kBase, "good");
    short_horizon = solve(Sub(kBase, "horizon: 20", "horizon: 10"), "short");
    // n = 2 and m = 2: the state dimension differs from the CSTR's 4.
    wrong_n = solve(
        "model: {type: linear, A: [[[1, 0], [0, 1]]], B: [[1, 0], [0, 1]]}\n"
        "initial_state: [1, 0]\nhorizon: 20\n"
        "cost: {state_weight: 1, control_weight: 1, terminal_weight: 1}\n",
        "wrong_n");
    // n = 4 and m = 1.
    wrong_m = solve(
        "model: {type: linear, A: [[[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]],"
        " B: [[1], [0], [0], [0]]}\n"
        "initial_state: [1, 0, 0, 0]\nhorizon: 20\n"
        "cost: {state_weight: 1, control_weight: 1, terminal_weight: 1}\n",
        "wrong_m");
    const nlohmann::json policy = nlohmann::json::parse(cli::Read(good));
    std::string text = policy.dump(1);
    const std::string problem = "\"problem\": {";
    const std::size_t at = text.find(problem);
    REQUIRE(at != std::string::npos);
    text.insert(at + problem.size(), "\n  \"horizon\": 3,");
    const std::size_t first = text.find("\"horizon\"", at),
                      second = text.find("\"horizon\"", first + 1);
    duplicate = (dir.path / "duplicate.json").string();
    cli::Write(duplicate, text);
    duplicate_message = duplicate + ":" + std::to_string(LineOf(text, second)) +
                        ":3: problem.horizon: duplicate key (first at line " +
                        std::to_string(LineOf(text, first)) + ")";
    nlohmann::json broken = policy;
    broken["policy"]["gains"][5].erase(0);
    missing_block = (dir.path / "missing_block.json").string();
    cli::Write(missing_block, broken.dump(1));
  }
};

std::vector<BadCase> Cases() {
  const std::string& b = kBase;
  const std::string kRnnWeights = cli::Read(cli::kSource + "/data/pendulum_rnn.json");
  const std::string kTrainBase = cli::Read(cli::Config("train_pendulum_tiny.yaml"));
  const std::string csv_ok_header = "i,t,u1,u2\n";
  std::string csv_rows;
  for (int i = 0; i < 20; ++i) csv_rows += std::to_string(i) + ",0,0.1,0.2\n";
  const std::string csv_file = "initial_controls: {file: @IN@/u.csv}\n";
  const auto box = [](const std::string& lower, const std::string& upper) {
    return "constraints:\n  control:\n    lower: " + lower + "\n    upper: " + upper + "\n";
  };
  const std::string rnn = Sub(cli::Read(cli::Config("pendulum_rnn_swingup.yaml")),
                              "weights: data/pendulum_rnn.json", "weights: @IN@/w.json");
  return {
      // YAML syntax, empty, not a mapping
      {"unclosed flow mapping", "solve", "model: {type: cstr\n  dt: 0.05\n", "",
       "YAML syntax error"},
      {"bad indentation", "solve", Sub(b, "  dt: 0.05", " dt: 0.05"), "", "YAML syntax error"},
      {"unclosed quote at the end", "solve", b + "output: {directory: \"out\n", "",
       "YAML syntax error"},
      {"empty file", "solve", "", "", "empty"},
      {"only comments", "solve", "# nothing here\n", "", "empty"},
      {"top level is a list", "solve", "- 1\n- 2\n", "", "expected a mapping at the top level"},
      {"top level is a scalar", "solve", "42\n", "", "expected a mapping at the top level"},
      // duplicate keys
      {"duplicate top-level key", "solve", b + "horizon: 30\n", "",
       "horizon: duplicate key (first at line 6)"},
      {"duplicate nested key", "solve", Sub(b, "  dt: 0.05\n", "  dt: 0.05\n  dt: 0.1\n"), "",
       ":4:3: model.dt: duplicate key (first at line 3)"},
      {"duplicate key in a flow mapping", "solve", b + "output: {format: json, format: csv}\n", "",
       "output.format: duplicate key"},
      {"duplicate key in a train config", "train", kTrainBase + "data:\n  seed: 2\n", "",
       "data: duplicate key"},
      // unknown keys
      {"unknown top-level key", "solve", b + "horizn: 3\n", "",
       "horizn: unknown key; did you mean 'horizon'"},
      {"unknown nested key", "solve", Sub(b, "  state_weight: 1", "  state_wieght: 1"), "",
       "cost.state_wieght: unknown key; did you mean 'state_weight'"},
      {"unknown key two levels down", "solve", b + "  regularization: {typ: none}\n", "",
       "solver.regularization.typ: unknown key; did you mean 'type'"},
      // missing required keys
      {"missing horizon", "solve", Sub(b, "horizon: 20\n", ""), "",
       "horizon: missing required key"},
      {"missing model.type", "solve", Sub(b, "  type: cstr\n", ""), "",
       "model.type: missing required key"},
      {"missing model.dt", "solve", Sub(b, "  dt: 0.05\n", ""), "",
       "model.dt: missing required key"},
      {"missing cost.control_weight", "solve", Sub(b, "  control_weight: [0.1, 0.2]\n", ""), "",
       "cost.control_weight: missing required key"},
      // wrong types
      {"horizon is a word", "solve", Sub(b, "horizon: 20", "horizon: ten"), "",
       "horizon: expected an integer"},
      {"dt is a list", "solve", Sub(b, "dt: 0.05", "dt: [0.05]"), "",
       "model.dt: expected a number"},
      {"cost is a scalar", "solve",
       Sub(Sub(Sub(Sub(b, "cost:\n", "cost: 3\n"), "  state_weight: 1\n", ""),
               "  control_weight: [0.1, 0.2]\n", ""),
           "  terminal_weight: [1, 1, 1, 1]\n", ""),
       "", "cost: expected a mapping"},
      {"method is a mapping", "solve", Sub(b, "  max_iterations: 3", "  method: {x: 1}"), "",
       "solver.method: expected one of"},
      {"model type typo", "solve", Sub(b, "type: cstr", "type: cstrr"), "",
       "model.type: expected one of"},
      // sizes
      {"initial_state too short", "solve", Sub(b, "[0.15, -0.03, 0.1, 0.0]", "[0.15, -0.03]"), "",
       "config.yaml:5:16: initial_state: expected a list of 4 numbers, found 2"},
      {"initial_history too short", "solve",
       Sub(b, "initial_state: [0.15, -0.03, 0.1, 0.0]", "initial_history: [[0, 0, 0, 0]]"), "",
       "initial_history: expected k+1 = 3 states"},
      {"state weight diagonal size", "solve", Sub(b, "state_weight: 1", "state_weight: [1, 1, 1]"),
       "", "cost.state_weight:"},
      {"control weight matrix size", "solve",
       Sub(b, "control_weight: [0.1, 0.2]", "control_weight: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]"),
       "", "cost.control_weight:"},
      {"target size", "solve",
       Sub(b, "  terminal_weight: [1, 1, 1, 1]", "  terminal_weight: [1, 1, 1, 1]\n  target: [1]"),
       "", "cost.target: expected a list of 4 numbers"},
      {"feedback state out of range", "simulate", b + "simulation: {feedback: {states: [5]}}\n",
       "--policy @POLICY@", "simulation.feedback.states"},
      {"feedback block beyond k", "simulate", b + "simulation: {feedback: {blocks: [3]}}\n",
       "--policy @POLICY@",
       "config.yaml:13:33: simulation.feedback.blocks: expected delay blocks j in 0..2 (the policy "
       "has k = 2, "
       "problem.delay_steps at @POLICY@:"},  // result.json is indented: the key's own line
      // out of range
      {"negative delay", "solve", Sub(b, "delay: 0.1", "delay: -0.1"), "",
       "model.delay: expected a delay >= 0"},
      {"delay interpolation not a choice", "solve",
       Sub(b, "delay: 0.1", "delay: 0.12\n  delay_interpolation: spline"), "",
       "model.delay_interpolation: expected one of linear, cubic; found 'spline'"},
      {"delay interpolation via --set", "solve", b, "--set model.delay_interpolation=2",
       "model.delay_interpolation:"},
      {"dt zero", "solve", Sub(b, "dt: 0.05", "dt: 0"), "", "model.dt: expected a number > 0"},
      {"dt negative", "solve", Sub(b, "dt: 0.05", "dt: -0.05"), "",
       "model.dt: expected a number > 0"},
      {"horizon zero", "solve", Sub(b, "horizon: 20", "horizon: 0"), "",
       "horizon: expected an integer in 1.."},
      {"horizon huge", "solve", Sub(b, "horizon: 20", "horizon: 100000000000"), "",
       "horizon: expected an integer in 1.."},
      {"horizon beyond long long", "solve",
       Sub(b, "horizon: 20", "horizon: 99999999999999999999999"), "",
       "horizon: expected an integer"},
      {"negative scalar weight", "solve", Sub(b, "state_weight: 1", "state_weight: -1"), "",
       "cost.state_weight:"},
      {"negative diagonal weight", "solve",
       Sub(b, "control_weight: [0.1, 0.2]", "control_weight: [0.1, -0.2]"), "",
       "cost.control_weight:"},
      {"asymmetric weight matrix", "solve",
       Sub(b, "terminal_weight: [1, 1, 1, 1]",
           "terminal_weight: [[2, 1, 0, 0], [0, 2, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]"),
       "",
       "config.yaml:10:20: cost.terminal_weight: expected a symmetric matrix, found "
       "cost.terminal_weight[1][0] = 0 "
       "but cost.terminal_weight[0][1] = 1"},
      {"indefinite weight matrix", "solve",
       Sub(b, "terminal_weight: [1, 1, 1, 1]",
           "terminal_weight: [[1, 2, 0, 0], [2, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]"),
       "",
       "config.yaml:10:20: cost.terminal_weight: expected a positive semidefinite weight, found "
       "smallest eigenvalue -"},
      {"NaN in the initial state", "solve",
       Sub(b, "[0.15, -0.03, 0.1, 0.0]", "[0.15, .nan, 0.1, 0.0]"), "",
       "initial_state[1]: expected a finite number"},
      {"Inf in the target", "solve",
       Sub(b, "  terminal_weight: [1, 1, 1, 1]",
           "  terminal_weight: [1, 1, 1, 1]\n  target: [.inf, 0, 0, 0]"),
       "", "cost.target[0]: expected a finite number"},
      {"-Inf as dt", "solve", Sub(b, "dt: 0.05", "dt: -.inf"), "",
       "model.dt: expected a finite number"},
      {"NaN via --set", "solve", b, "--set solver.regularization.initial=.nan",
       "solver.regularization.initial:"},
      {"negative max_iterations", "solve", Sub(b, "max_iterations: 3", "max_iterations: -1"), "",
       "solver.max_iterations: expected an integer in 0.."},
      {"line search alpha above 1", "solve", b + "  line_search: {type: fixed, alpha: 1.5}\n", "",
       "solver.line_search.alpha:"},
      {"line search expansion below 1", "solve", b + "  line_search: {max_alpha: 0.5}\n", "",
       "solver.line_search.max_alpha: expected a number in [1, 1024]"},
      // initial-control files
      {"initial controls file missing", "solve", b + csv_file, "",
       "config.yaml:13:26: initial_controls.file: @IN@/u.csv: cannot open"},
      {"initial controls file is a directory", "solve", b + "initial_controls: {file: @IN@}\n", "",
       "config.yaml:13:26: initial_controls.file: @IN@: is a directory"},
      {"initial controls file empty",
       "solve",
       b + csv_file,
       "",
       "initial_controls.file:",
       {{"u.csv", ""}}},
      {"initial controls file truncated",
       "solve",
       b + csv_file,
       "",
       "u.csv:3: initial_controls.file: expected 20 control rows (horizon at @CFG@:6:10), found 2",
       {{"u.csv", csv_ok_header + "0,0,0.1,0.2\n1,0,0.1,0.2\n"}}},
      {"initial controls without u2",
       "solve",
       b + csv_file,
       "",
       "u.csv:1: initial_controls.file: expected a header with columns u1..u2 (m = 2), found no "
       "column 'u2' in 'i,t,u1'",
       {{"u.csv", SubAll(SubAll(csv_ok_header + csv_rows, ",u2", ""), ",0.2\n", "\n")}}},
      {"initial controls with a word",
       "solve",
       b + csv_file,
       "",
       "u.csv:5:5: initial_controls.file: column u1: expected a finite number, found 'abc'",
       {{"u.csv", csv_ok_header + Sub(csv_rows, "3,0,0.1,0.2", "3,0,abc,0.2")}}},
      {"initial controls with nan",
       "solve",
       b + csv_file,
       "",
       "u.csv:5:5: initial_controls.file: column u1: expected a finite number, found 'nan'",
       {{"u.csv", csv_ok_header + Sub(csv_rows, "3,0,0.1,0.2", "3,0,nan,0.2")}}},
      {"initial controls with a short row",
       "solve",
       b + csv_file,
       "",
       "u.csv:5:8: initial_controls.file: column u2: expected a finite number, found no field (the "
       "row has 3 fields)",
       {{"u.csv", csv_ok_header + Sub(csv_rows, "3,0,0.1,0.2", "3,0,0.1")}}},
      {"initial controls list size", "solve", b + "initial_controls: [1, 2, 3]\n", "",
       "initial_controls: expected a list of 2"},
      // constraints.control; the bounds start at line 15 of b + box(...)
      {"control bounds of the wrong length", "solve", b + box("[-0.5, -0.5, -0.5]", "0.5"), "",
       "config.yaml:15:12: constraints.control.lower: expected a number or a list of m = 2 numbers "
       "(one per "
       "control), found 3"},
      {"control bounds lower > upper", "solve", b + box("[0.5, -0.5]", "[-0.5, 0.5]"), "",
       "config.yaml:16:12: constraints.control.upper: expected lower <= upper for control 1, found "
       "lower 0.5 > "
       "upper -0.5"},
      {"control bound NaN", "solve", b + box(".nan", "0.5"), "",
       "config.yaml:15:12: constraints.control.lower: expected a number (-.inf and .inf allowed), "
       "found NaN"},
      {"control bound NaN in a list", "solve", b + box("-0.5", "[0.5, .nan]"), "",
       "config.yaml:16:18: constraints.control.upper[1]: expected a number (-.inf and .inf "
       "allowed), found NaN"},
      {"control bound is a word", "solve", b + box("low", "0.5"), "",
       "config.yaml:15:12: constraints.control.lower: expected a number (-.inf and .inf allowed), "
       "found 'low'"},
      {"control bounds for another m (pendulum, m = 1)", "solve",
       "model: {type: pendulum}\ninitial_state: at_rest\nhorizon: 10\ncost: {type: "
       "pendulum_angle}\n" +
           box("[-1, -1]", "1"),
       "",
       "config.yaml:7:12: constraints.control.lower: expected a number or a list of m = 1 numbers"},
      {"control bounds without lower or upper", "solve", b + "constraints:\n  control: {}\n", "",
       "constraints.control.lower: missing required key (expected lower and/or upper)"},
      {"control bounds unknown key", "solve", b + "constraints:\n  control: {lowr: 1}\n", "",
       "constraints.control.lowr: unknown key; did you mean 'lower'"},
      {"simulation.saturate not a boolean", "solve",
       b + box("-1", "1") + "simulation: {saturate: maybe}\n", "", "simulation.saturate: expected"},
      // weights files of an rnn
      {"weights file missing", "solve", rnn, "", "model.weights:"},
      {"weights file empty", "solve", rnn, "", "w.json", {{"w.json", ""}}},
      {"weights file truncated",
       "solve",
       rnn,
       "",
       "w.json",
       {{"w.json", kRnnWeights.substr(0, kRnnWeights.size() / 2)}}},
      {"weights file state_dim inconsistent",
       "solve",
       rnn,
       "",
       "lag_weights[0]: expected a 31 x 31 matrix",
       {{"w.json", Sub(kRnnWeights, "\"state_dim\": 32", "\"state_dim\": 31")}},
       "w\\.json:11:[0-9]+: lag_weights\\[0\\]"},
      {"weights file unknown format",
       "solve",
       rnn,
       "",
       "format",
       {{"w.json", Sub(kRnnWeights, "\"ddpd-delayed-rnn\"", "\"something-else\"")}}},
      {"weights file with an unknown key",
       "solve",
       rnn,
       "",
       "w.json",
       {{"w.json", Sub(kRnnWeights, "\"version\": 1,", "\"version\": 1, \"extra\": 3,")}}},
      {"weights delay disagrees with model.delay",
       "solve",
       rnn,
       "--set model.delay=0.5",
       "model.delay:",
       {{"w.json", kRnnWeights}}},
      // JSON: repeated keys (nlohmann would keep the last silently), syntax at line:column, and
      // errors found after parsing at the line:column of the value
      {"weights file with a repeated key",
       "solve",
       rnn,
       "",
       "model.weights: cannot use the weights file @IN@/w.json:5:3: delay_steps: duplicate key "
       "(first at line 4)",
       {{"w.json", Sub(kRnnWeights, "\"version\": 1,", "\"version\": 1,\n  \"delay_steps\": 3,")}}},
      {"weights file with a repeated nested key",
       "solve",
       rnn,
       "",
       "observation.kind: duplicate key (first at line ",
       {{"w.json",
         Sub(kRnnWeights, "\"kind\": \"pendulum\"", "\"kind\": \"pendulum\", \"kind\": \"none\"")}},
       "w\\.json:[0-9]+:[0-9]+: observation\\.kind: duplicate"},
      {"weights file with a repeated key in the training record",
       "solve",
       rnn,
       "",
       "training.tool: duplicate key",
       {{"w.json", Sub(kRnnWeights, "\"tool\": \"ddpd train\"",
                       "\"tool\": \"ddpd train\", \"tool\": \"x\"")}}},
      {"weights file syntax error",
       "solve",
       rnn,
       "",
       "@IN@/w.json:5:19: state_dim: not valid JSON: syntax error while parsing object key",
       {{"w.json", Sub(kRnnWeights, "\"state_dim\": 32,", "\"state_dim\": 32,,")}}},
      {"weights file number overflow",
       "solve",
       rnn,
       "",
       "@IN@/w.json:9:9: dt: not valid JSON: number overflow",
       {{"w.json", Sub(kRnnWeights, "\"dt\": 0.02", "\"dt\": 1e999")}}},
      // Nesting beyond kMaxJsonDepth = 256 (a 10^6-deep list crashed the copy of the training
      // record; a 30,000-deep object took 1 GB of key paths): refused while parsing.
      {"weights file with a 10^6-deep list",
       "solve",
       rnn,
       "",
       "[0][0]...: expected at most 256 levels of nested lists and objects, found a list opening "
       "level 257",
       {{"w.json", Sub(kRnnWeights, "\"training\": {",
                       "\"training\": {\"deep\": " + Nested("[", "]", 1000000) + ",")}},
       "w\\.json:[0-9]+:[0-9]+: training\\.deep\\[0\\]\\[0\\]"},
      {"weights file with a 30000-deep object",
       "solve",
       rnn,
       "",
       ".a.a...: expected at most 256 levels of nested lists and objects, found an object opening "
       "level 257",
       {{"w.json", Sub(kRnnWeights, "\"training\": {",
                       "\"training\": {\"deep\": " + Nested("{\"a\": ", "}", 30000, "1") + ",")}},
       "w\\.json:[0-9]+:[0-9]+: training\\.deep\\.a\\.a"},
      {"weights file with a deep recorded plant",
       "solve",
       rnn,
       "",
       ".x.x...: expected at most 256 levels of nested lists and objects",
       {{"w.json", Sub(kRnnWeights, "\"kind\": \"pendulum\",",
                       "\"kind\": \"pendulum\", \"plant\": {\"type\": \"linear\", \"A\": " +
                           Nested("{\"x\": ", "}", 5000, "1") + "},")}},
       "w\\.json:[0-9]+:[0-9]+: observation\\.plant\\.A\\.x\\.x"},
      {"weights file lag count at its line",
       "solve",
       rnn,
       "",
       "@IN@/w.json:10:18: lag_weights: expected k+1 = 3 entries (delay_steps = 2), found a list "
       "of 4 entries",
       {{"w.json", Sub(kRnnWeights, "\"delay_steps\": 3", "\"delay_steps\": 2")}}},
      // --set
      {"--set unknown key", "solve", b, "--set model.dely=0.1",
       "model.dely: unknown key; did you mean 'delay'"},
      {"--set value does not parse", "solve", b, "--set \"horizon=[1,\"", "horizon"},
      {"--set without =", "solve", b, "--set horizon", "--set horizon"},
      {"--set below a list", "solve", b, "--set initial_state.x=3", "initial_state.x"},
      {"--set empty path", "solve", b, "--set =3", "--set =3"},
      {"--set empty path segment", "solve", b, "--set model..dt=3",
       "model..dt: malformed key path"},
      {"--set indexed path", "solve", b, "--set cost.state_weight[0]=3",
       "cost.state_weight[0]: unknown key"},
      // An endless tree: the node bound stops it (it used to be read as a list for model).
      {"--set alias to itself", "solve", b, "--set \"model=&a [*a]\"",
       "the document expands to more than 4000000 YAML nodes"},
      {"non-scalar key", "solve", b + "? [1, 2]\n: 3\n", "", "?: unknown key"},
      {"ragged lag matrix", "solve",
       "model: {type: linear, A: [[[1, 0], [0]]], B: [[1], [0]]}\ninitial_state: [1, 0]\nhorizon: "
       "5\n"
       "cost: {state_weight: 1, control_weight: 1, terminal_weight: 1}\n",
       "", "model.A[0][1]: expected a list of 2 numbers"},
      {"empty input matrix", "solve",
       "model: {type: linear, A: [[[1, 0], [0, 1]]], B: []}\ninitial_state: [1, 0]\nhorizon: 5\n"
       "cost: {state_weight: 1, control_weight: 1, terminal_weight: 1}\n",
       "", "model.B: expected a 2 x c matrix"},
      {"--set wrong type", "solve", b, "--set cost.window=3",
       "cost.window: expected one of history, current"},
      {"output.timings not a boolean", "solve", b + "output: {timings: yes}\n", "",
       "config.yaml:13:19: output.timings: expected one of true, false; found 'yes'"},
      // simulate policies
      {"policy with another n",
       "simulate",
       b,
       "--policy @POLICY_N@",
       "found the policy's n = 2",
       {},
       "wrong_n/result\\.json:[1-9][0-9]+:[0-9]+: problem\\.state_dim: expected the plant's n = 4 "
       "\\(model at \\S*config\\.yaml:2:3\\)"},
      {"policy with another m",
       "simulate",
       b,
       "--policy @POLICY_M@",
       "found the policy's m = 1",
       {},
       "wrong_m/result\\.json:[1-9][0-9]+:[0-9]+: problem\\.control_dim: expected the plant's m = "
       "2 \\(model at \\S*config\\.yaml:2:3\\)"},
      {"policy with a shorter horizon",
       "simulate",
       b,
       "--policy @POLICY_SHORT@",
       "problem.horizon: expected a policy horizon of at least the plant's 20 (horizon at "
       "@CFG@:6:10), found 10",
       {},
       "short/result\\.json:[1-9][0-9]+:[0-9]+: problem\\.horizon"},
      {"policy file with a repeated key", "simulate", b, "--policy @POLICY_DUP@",
       "@POLICY_DUP_MESSAGE@"},
      {"policy gains missing a block",
       "simulate",
       b,
       "--policy @POLICY_BLOCK@",
       "policy.gains[5]: expected k+1 = 3 gain blocks (problem.delay_steps = 2), found a list of 2 "
       "entries",
       {},
       "missing_block\\.json:[0-9]+:[0-9]+: policy\\.gains\\[5\\]"},
      {"policy file empty",
       "simulate",
       b,
       "--policy @IN@/p.json",
       "@IN@/p.json:1:1: not valid JSON",
       {{"p.json", ""}}},
      {"plant of other sizes than the cost", "simulate",
       b + "simulation:\n  plant:\n    model: {type: pendulum}\n    initial_state: at_rest\n",
       "--policy @POLICY@",
       "config.yaml:15:12: simulation.plant.model: expected a plant of the quadratic cost's sizes "
       "n = 4, m = 2 "
       "(cost.state_weight at @CFG@:8:17), found n = 2, m = 1"},
      {"policy file nested 10^6 deep",
       "simulate",
       b,
       "--policy @IN@/p.json",
       "@IN@/p.json:1:257: "
       "[0][0][0][0][0][0][0][0][0][0][0][0][0][0][0][0][0][0][0][0][0][0][0][0][0][0]...: "
       "expected at most 256 levels of nested lists and objects, found a list opening level 257",
       {{"p.json", Nested("[", "]", 1000000)}}},
      {"policy file nested 30000 deep",
       "simulate",
       b,
       "--policy @IN@/p.json",
       "@IN@/p.json:1:1543: "
       "problem.a.a.a.a.a.a.a.a.a.a.a.a.a.a.a.a.a.a.a.a.a.a.a.a.a.a.a.a.a.a.a.a.a.a.a.a...: "
       "expected at most 256 levels of nested lists and objects, found an object opening level 257",
       {{"p.json", "{\"problem\": " + Nested("{\"a\": ", "}", 30000, "1") + "}"}}},
      {"policy file missing", "simulate", b, "--policy @IN@/none.json", "none.json"},
      {"policy file is a directory", "simulate", b, "--policy @IN@", "--policy: is a directory"},
      {"policy file truncated",
       "simulate",
       b,
       "--policy @IN@/p.json",
       "@IN@/p.json:1:14: summary: not valid JSON",
       {{"p.json", "{\"summary\": {"}}},
      {"simulation samples zero", "simulate", b + "simulation: {samples: 0}\n", "--policy @POLICY@",
       "simulation.samples:"},
      {"simulation noise negative", "simulate", b + "simulation: {noise: -1}\n",
       "--policy @POLICY@", "simulation.noise:"},
      {"simulation feedback word", "simulate", b + "simulation: {feedback: some}\n",
       "--policy @POLICY@", "simulation.feedback:"},
      // mpc: every key typed and bounded, at its line
      {"mpc unknown key",
       "mpc",
       b + "mpc:\n  step: 10\n",
       "",
       "mpc.step: unknown key; did you mean 'steps'",
       {},
       "config\\.yaml:14:3: mpc\\.step"},
      {"mpc steps a word",
       "mpc",
       b + "mpc:\n  steps: ten\n",
       "",
       "mpc.steps: expected an integer",
       {},
       "config\\.yaml:14:10: mpc\\.steps"},
      {"mpc steps zero", "mpc", b + "mpc: {steps: 0}\n", "",
       "mpc.steps: expected an integer in 1.."},
      {"mpc horizon negative", "mpc", b + "mpc: {horizon: -3}\n", "",
       "mpc.horizon: expected an integer in 1.."},
      {"mpc shrinking not a bool", "mpc", b + "mpc: {shrinking: maybe}\n", "",
       "mpc.shrinking: expected one of"},
      {"mpc resolve_every beyond the horizon", "mpc", b + "mpc: {horizon: 5, resolve_every: 6}\n",
       "", "mpc.resolve_every: expected an integer in 1..5 (at most mpc.horizon), found 6"},
      {"mpc max_iterations negative", "mpc", b + "mpc: {max_iterations: -1}\n", "",
       "mpc.max_iterations: expected an integer in 0.."},
      {"mpc samples zero", "mpc", b + "mpc: {samples: 0}\n", "",
       "mpc.samples: expected an integer in 1.."},
      {"mpc seed negative", "mpc", b + "mpc: {seed: -1}\n", "",
       "mpc.seed: expected an integer in 0.."},
      {"mpc noise negative", "mpc", b + "mpc: {noise: -0.1}\n", "", "mpc.noise:"},
      {"mpc noise a list", "mpc", b + "mpc: {noise: [0.1]}\n", "", "mpc.noise: expected a number"},
      {"mpc threads too many", "mpc", b + "mpc: {threads: 5000}\n", "",
       "mpc.threads: expected an integer in 0..1024"},
      {"mpc is a list", "mpc", b + "mpc: [1, 2]\n", "", "mpc:"},
      {"mpc plant unknown key", "mpc", b + "mpc: {plant: {modl: {type: cstr}}}\n", "",
       "mpc.plant.modl: unknown key"},
      {"mpc plant of another n", "mpc",
       b + "mpc: {plant: {model: {type: pendulum}, initial_state: [0, 0]}}\n", "",
       "mpc.plant.model:"},
      {"mpc resolve_every via --set", "mpc", b, "--set mpc.resolve_every=0",
       "mpc.resolve_every: expected an integer in 1.."},
      {"simulation observer word", "simulate", b + "simulation: {observer: kalmann}\n",
       "--policy @POLICY@", "simulation.observer: expected one of"},
      {"simulation observer without a network", "simulate", b + "simulation: {observer: network}\n",
       "--policy @POLICY@",
       "simulation.observer: expected none: an observer needs a policy solved on a network"},
      {"simulation kalman without a network", "simulate", b + "simulation: {observer: kalman}\n",
       "--policy @POLICY@",
       "simulation.observer: expected none: an observer needs a policy solved on a network"},
      {"simulation kalman section for observer network", "simulate",
       b + "simulation: {observer: network, kalman: {measurement_noise: 1e-4}}\n",
       "--policy @POLICY@",
       "simulation.kalman: expected no kalman section: it tunes observer: kalman, and the observer "
       "is network"},
      {"simulation kalman unknown key", "simulate",
       b + "simulation: {observer: kalman, kalman: {process_noise: 1}}\n", "--policy @POLICY@",
       "simulation.kalman.process_noise: unknown key (valid keys here: hidden_process_noise,"},
      {"simulation kalman zero measurement noise", "simulate",
       b + "simulation: {observer: kalman, kalman: {measurement_noise: 0}}\n", "--policy @POLICY@",
       "simulation.kalman.measurement_noise: expected a number > 0, found 0"},
      {"mpc observer word", "mpc", b + "mpc: {observer: ekf}\n", "",
       "mpc.observer: expected one of"},
      {"mpc observer on a model that sees the plant", "mpc", b + "mpc: {observer: kalman}\n", "",
       "mpc.observer: expected no observer: the model has the plant's n = "},
      {"mpc kalman negative variance", "mpc",
       b + "mpc: {observer: kalman, kalman: {hidden_process_noise: -1}}\n", "",
       "mpc.kalman.hidden_process_noise: expected a number >= 0, found -1"},
      // train configs
      {"train unknown key", "train",
       Sub(kTrainBase, "  seed: 1\noutput:", "  seed: 1\n  epoch: 3\noutput:"), "",
       "training.epoch: unknown key; did you mean 'epochs'"},
      {"train negative learning rate", "train", kTrainBase, "--set training.learning_rate=-1",
       "training.learning_rate:"},
      {"train visible not 2", "train", kTrainBase, "--set network.visible=3", "network.visible:"},
      {"train zero trajectories", "train", kTrainBase, "--set data.trajectories=0",
       "data.trajectories:"},
      {"train config is a directory", "train", "@DIR@", "", "in: is a directory"},
      {"solve config is a directory", "solve", "@DIR@", "", "in: is a directory"},
      {"train syntax error", "train", "data: [1, 2\n", "", "YAML syntax error"},
      {"train top level list", "train", "- 1\n", "", "expected a mapping at the top level"},
      {"train NaN", "train", kTrainBase, "--set pendulum.mass=.nan", "pendulum.mass:"},
      // Any plant through an observation.
      {"train plant given twice", "train", "pendulum: {mass: 0.1}\nplant: {type: cartpole}\n", "",
       "config.yaml:1:11: pendulum: the plant is given twice"},
      {"train plant of an unknown type", "train", "plant: {type: cartpol}\n", "",
       "config.yaml:1:15: plant.type: expected one of"},
      {"train plant without a rest state", "train", "plant: {type: linear}\n", "",
       "config.yaml:1:8: plant: the linear plant has no rest state"},
      {"train observation not of the plant", "train",
       "plant: {type: cartpole}\nobservation: {type: pendulum_positions}\n", "",
       "config.yaml:2:21: observation.type: the observation 'pendulum' is not one of the cartpole "
       "plant's"},
      {"train observation expression with an unknown name", "train",
       "plant: {type: cartpole}\nobservation:\n  expressions: [x, sin(phi)]\n", "",
       "config.yaml:3:20: observation.expressions[1]: column 5: expected a state, control, "
       "parameter, t or pi, found the unknown name 'phi'"},
      {"train observation both type and expressions", "train",
       "plant: {type: cartpole}\nobservation: {type: cartpole_positions, expressions: [x]}\n", "",
       "observation.expressions: give either type:"},
      {"train visible not the observation's dimension", "train",
       "plant: {type: cartpole}\nnetwork: {visible: 2}\n", "",
       "config.yaml:2:20: network.visible: expected an integer in 3..3 (the observation's "
       "dimension)"},
      {"train input bound of the wrong length", "train",
       "plant: {type: cartpole}\nexcitation: {input_bound: [1, 2]}\n", "",
       "excitation.input_bound:"},
      {"train excitation key given twice", "train",
       "excitation: {min_frequency: 0.1}\ndata: {min_frequency: 0.2}\n", "",
       "config.yaml:2:23: data.min_frequency: given twice"},
      {"train negative input bound in a list", "train", "excitation: {input_bound: [-1]}\n", "",
       "excitation.input_bound[0]: expected a finite number >= 0"},
      {"train output.timings not a boolean", "train", kTrainBase, "--set output.timings=maybe",
       "output.timings: expected one of true, false; found 'maybe'"},
      // Resource limits and messages.
      {"delay / dt beyond the limit on k", "solve", Sub(b, "dt: 0.05", "dt: 1e-8"), "",
       "model.delay: expected k = delay / dt of at most 1000000, found 0.1 / 1e-08 = 10000000, "
       "which exceeds the limit on k"},
      {"empty output directory", "solve", b, "--set 'output.directory=\"\"'",
       "output.directory: expected a directory path, found an empty string"},
      {"aliases expanding to a 10000 x 10000 matrix", "solve", AliasBomb(), "",
       "the document expands to more than 4000000 YAML nodes"},
      // Huge models (the expression compiler's dense tables took 40 GB for 10^5 controls; the
      // PSD check decomposed dense 10^4 x 10^4 weights; name checks were quadratic): refused
      // before anything of that size is allocated (test_io_memory_bounds times them).
      {"10^5 controls with a quadratic cost", "solve",
       HugeModel(1, 100000, 0, kQuadraticCostInline, "x0 + u0"), "",
       "cost.control_weight: expected a model of at most 2048 states and controls for a "
       "quadratic cost (its weights are dense matrices), found 100000"},
      {"10^5 controls with an expression cost",
       "solve",
       HugeModel(1, 100000, 0, "{type: expression, stage: x0^2 + u0^2, terminal: x0^2}", "x0 + u0"),
       "",
       "this solve would need about",
       {},
       "n = 1, m = 100000, k = 0, N = 2"},
      {"10^5 parameters and a misspelt one", "solve",
       HugeModel(1, 1, 100000, kQuadraticCostInline, "x0 + q99999*u0"), "",
       "model.equations.x0: column 6 of the expression: expected a state, control, parameter, t "
       "or pi, found the unknown name 'q99999'; did you mean 'p99999'?"},
      {"4000 states beyond the compile budget", "solve",
       HugeModel(4000, 1, 0, kQuadraticCostInline), "",
       "model.equations: expected a model whose equations and their first and second "
       "derivatives take at most 50000000 operations to build"},
      {"train data not finite: huge dt", "train", kTrainBase, "--set pendulum.dt=1e10",
       "pendulum.dt: the generated training data is not finite"},
      {"train data not finite: cart-pole with a huge dt", "train",
       "plant: {type: cartpole, dt: 1e10}\n"
       "data: {trajectories: 4, steps: 5}\ntraining: {epochs: 1}\n",
       "", "plant.dt: the generated training data is not finite"},
      {"train data not finite: huge input bound", "train", kTrainBase,
       "--set data.input_bound=1e308", "the generated training data is not finite"},
      {"memory above --max-memory", "solve", b, "--set horizon=10000000 --max-memory 8G",
       "this solve would need about"},
      // Expression models and costs: the YAML value's file:line:column, then the
      // column inside the expression.
      {"expression: unknown name with did-you-mean", "solve",
       Sub(kOde, "delay(x, tau)", "delay(x, taw)"), "",
       "config.yaml:9:8: model.equations.v: column 13 of the expression: expected a state, "
       "control, parameter, t or pi, "
       "found the unknown name 'taw'; did you mean 'tau'?"},
      {"expression: unknown function with did-you-mean", "solve", Sub(kOde, "-a*", "-sinn(a)*"), "",
       "config.yaml:9:8: model.equations.v: column 2 of the expression: expected a function name "
       "before '(', found "
       "'sinn'; did you mean 'sin'?"},
      {"expression: a state without an equation", "solve", Sub(kOde, "    x: v\n", ""), "",
       "config.yaml:4:12: model.states[0]: expected an equation for every state (dx/dt), found "
       "none for 'x'"},
      {"expression: an equation for an unknown state", "solve",
       Sub(kOde, "    x: v\n", "    x: v\n    y: x\n"), "",
       "config.yaml:9:5: model.equations.y: expected an equation for a declared state, found the "
       "unknown state 'y'"},
      {"expression: a duplicate state", "solve", Sub(kOde, "states: [x, v]", "states: [x, v, x]"),
       "",
       "config.yaml:4:18: model.states[2]: expected a state name used once, found 'x', already "
       "declared as state 0"},
      {"expression: a control named like a state", "solve",
       Sub(kOde, "controls: [u]", "controls: [x]"), "",
       "config.yaml:5:14: model.controls[0]: expected a control name used once, found 'x', already "
       "declared as state 0"},
      {"expression: a parameter named like a state", "solve",
       Sub(kOde, "tau: 0.3}", "tau: 0.3, x: 1}"), "",
       "config.yaml:6:37: model.parameters.x: expected a parameter name used once, found 'x', "
       "already declared as state 0"},
      {"expression: a control that shadows a function", "solve",
       Sub(kOde, "controls: [u]", "controls: [sin]"), "",
       "config.yaml:5:14: model.controls[0]: expected a control name that is not a function, lag, "
       "delay, t or pi, "
       "found 'sin', which would shadow the built-in"},
      {"expression: a parameter that shadows a function", "solve",
       Sub(kOde, "tau: 0.3}", "tau: 0.3, exp: 1}"), "",
       "config.yaml:6:39: model.parameters.exp: expected a parameter name that is not a function"},
      {"expression: a negative delay", "solve", Sub(kOde, "tau: 0.3", "tau: -0.3"), "",
       "config.yaml:9:8: model.equations.v: column 13 of the expression: expected a delay >= 0 "
       "(seconds), found -0.3"},
      {"expression: a non-finite constant delay", "solve",
       Sub(kOde, "delay(x, tau)", "delay(x, tau*1e308*10)"), "",
       "config.yaml:9:8: model.equations.v: column 22 of the expression: expected a finite value, "
       "found inf (a constant subexpression)"},
      {"expression: a negative max_delay", "solve",
       Sub(kOde, "  dt: 0.1\n", "  dt: 0.1\n  max_delay: -1\n"), "",
       "config.yaml:4:14: model.max_delay: expected a finite max_delay >= 0 (seconds), found -1"},
      {"expression: --set of a parameter the file does not declare", "solve", kOde,
       "--set model.parameters.tauu=0.2",
       "--set model.parameters.tauu=0.2: model.parameters.tauu: expected a parameter declared in "
       "the file's "
       "model.parameters (--set changes a value, it does not add a name), found the new name "
       "'tauu'; did you mean 'tau'?"},
      {"expression: a varying delay without max_delay", "solve",
       Sub(kOde, "delay(x, tau)", "delay(x, tau*x)"), "",
       "config.yaml:9:8: model.equations.v: column 13 of the expression: expected model.max_delay "
       "(seconds) for a delay that varies, found a delay that depends on states, controls or t, "
       "and no model.max_delay"},
      {"expression: a delayed control in a model that declares no controls", "solve",
       Sub(Sub(kOde, "controls: [u]", "controls: []"), "-a*delay(x, tau) + u",
           "-a*x + delay(u, tau)"),
       "",
       "config.yaml:9:8: model.equations.v: column 14 of the expression: expected a state or a "
       "control as the first argument of delay(), found the unknown name 'u'; the model declares "
       "no controls: a delayed control must be listed under controls"},
      // initial_control_history (a model with dead time: u read 0.3 s = 3 steps back)
      {"initial control history of the wrong length", "solve",
       Sub(kOde, "delay(x, tau) + u", "delay(x, tau) + delay(u, tau)") +
           "initial_control_history: [0, 1]\n",
       "", "config.yaml:18:26: initial_control_history: expected a list of 1 numbers, found 2"},
      {"initial control history not a list", "solve",
       Sub(kOde, "delay(x, tau) + u", "delay(x, tau) + delay(u, tau)") +
           "initial_control_history: ones\n",
       "",
       "config.yaml:18:26: initial_control_history: expected 'zeros', a list of m numbers (the "
       "controls at every step before t = 0) or {file: path.csv}, found 'ones'"},
      {"initial control history file too short",
       "solve",
       Sub(kOde, "delay(x, tau) + u", "delay(x, tau) + delay(u, tau)") +
           "initial_control_history: {file: @IN@/past.csv}\n",
       "",
       "@IN@/past.csv:3: initial_control_history.file: expected 3 rows (one per past step, "
       "newest first: the longest dead time is 3 steps), found 2",
       {{"past.csv", "u\n0.5\n0.25\n"}}},
      {"expression: a negative constant delay", "solve",
       Sub(kOde, "delay(x, tau)", "delay(u, -tau)"), "",
       "config.yaml:9:8: model.equations.v: column 13 of the expression: expected a delay >= 0 "
       "(seconds), found -0.3"},
      {"expression: a negative lag", "solve", Sub(kOde, "delay(x, tau)", "lag(x, -1)"), "",
       "config.yaml:9:8: model.equations.v: column 11 of the expression: expected a non-negative "
       "whole number of "
       "steps, found -1"},
      {"expression: delay() in a discrete model", "solve", Sub(kOde, "type: ode", "type: discrete"),
       "",
       "config.yaml:9:8: model.equations.v: column 4 of the expression: expected lag(name, steps) "
       "(delay(name, "
       "seconds) needs an ode model with a time step dt), found 'delay('"},
      {"expression: an implicit integrator on a discrete model", "solve",
       Sub(Sub(kOde, "type: ode", "type: discrete\n  integrator: implicit_euler"), "delay(x, tau)",
           "lag(x, 3)"),
       "",
       "config.yaml:3:15: model.integrator: expected no integrator (a discrete model gives "
       "x_{i+1} itself), found 'implicit_euler'"},
      {"expression: a Newton tolerance of 0", "solve",
       Sub(kOde, "dt: 0.1", "dt: 0.1\n  integrator: trapezoidal\n  newton_tolerance: 0"), "",
       "config.yaml:5:21: model.newton_tolerance: expected a number > 0, found 0"},
      {"expression: a Newton iteration limit of 0", "solve",
       Sub(kOde, "dt: 0.1", "dt: 0.1\n  integrator: implicit_euler\n  newton_max_iterations: 0"),
       "",
       "config.yaml:5:26: model.newton_max_iterations: expected an integer in 1..1000, found 0"},
      {"expression: a syntax error", "solve", Sub(kOde, "delay(x, tau) + u", "delay(x, tau) + * u"),
       "",
       "config.yaml:9:8: model.equations.v: column 20 of the expression: expected a number, a name "
       "or '(', found '*'"},
      {"expression: a malformed number", "solve", Sub(kOde, "-a*", "-1e*"), "",
       "config.yaml:9:8: model.equations.v: column 3 of the expression: expected digits after the "
       "exponent 'e', found '*'"},
      {"expression: a function with the wrong number of arguments", "solve",
       Sub(kOde, "+ u", "+ atan2(u)"), "",
       "config.yaml:9:8: model.equations.v: column 20 of the expression: expected atan2() with 2 "
       "arguments, found 1 argument"},
      {"expression: an empty equation", "solve", Sub(kOde, "    x: v", "    x: ''"), "",
       "config.yaml:8:8: model.equations.x: column 1 of the expression: expected an expression, "
       "found an empty string"},
      {"expression: a non-scalar equation", "solve", Sub(kOde, "    x: v", "    x: [v]"), "",
       "config.yaml:8:8: model.equations.x: expected an expression (a string), found a list of 1 "
       "entry"},
      {"expression: equations not a mapping", "solve",
       Sub(kOde, "  equations:\n    x: v\n    v: -a*delay(x, tau) + u\n", "  equations: [v, u]\n"),
       "",
       "config.yaml:7:14: model.equations: expected a mapping state: expression, found a list of 2 "
       "entries"},
      {"expression: states not a list", "solve", Sub(kOde, "states: [x, v]", "states: x"), "",
       "config.yaml:4:11: model.states: expected a list of names, e.g. [x1, x2], found 'x'"},
      {"expression: parameters not a mapping", "solve", Sub(kOde, "{a: 2.0, tau: 0.3}", "[a, tau]"),
       "",
       "config.yaml:6:15: model.parameters: expected a mapping of name: number, e.g. {a: 2.0}, "
       "found a list of 2 entries"},
      {"expression: a parameter that is not a number", "solve", Sub(kOde, "a: 2.0", "a: two"), "",
       "model.parameters.a: expected a number"},
      {"expression: a missing equations key", "solve",
       Sub(kOde, "  equations:\n    x: v\n    v: -a*delay(x, tau) + u\n", ""), "",
       "model.equations: missing required key"},
      {"expression cost: a syntax error", "solve",
       Sub(kOde, kQuadraticCost, "  type: expression\n  stage: x^2 + (u\n"), "",
       "config.yaml:14:10: cost.stage: column 9 of the expression: expected ')' to close the '(' "
       "at column 7, found "
       "the end of the expression"},
      {"expression cost: an unknown name", "solve",
       Sub(kOde, kQuadraticCost, "  type: expression\n  stage: x^2 + vv\n"), "",
       "config.yaml:14:10: cost.stage: column 7 of the expression: expected a state, control, "
       "parameter, t or pi, found "
       "the unknown name 'vv'; did you mean 'v'?"},
      {"expression cost: an empty stage", "solve",
       Sub(kOde, kQuadraticCost, "  type: expression\n  stage: ''\n"), "",
       "config.yaml:14:10: cost.stage: column 1 of the expression: expected an expression, found "
       "an empty string"},
      {"expression cost: a missing stage", "solve",
       Sub(kOde, kQuadraticCost, "  type: expression\n  terminal: x^2\n"), "",
       "cost.stage: missing required key"},
      {"expression cost: a control in the terminal cost", "solve",
       Sub(kOde, kQuadraticCost, "  type: expression\n  stage: x^2\n  terminal: x^2 + u^2\n"), "",
       "config.yaml:15:13: cost.terminal: column 7 of the expression: expected no control in the "
       "terminal cost (it "
       "depends on the final state, parameters and t), found the control 'u'"},
      {"expression cost: a past control in the terminal cost", "solve",
       Sub(kOde, kQuadraticCost, "  type: expression\n  stage: x^2\n  terminal: x^2 + lag(u, 1)\n"),
       "",
       "config.yaml:15:13: cost.terminal: column 11 of the expression: expected no control in the "
       "terminal cost (it depends on the final state, parameters and t), found the control 'u'"},
      {"expression cost: lag() of an unknown name", "solve",
       Sub(kOde, kQuadraticCost, "  type: expression\n  stage: x^2 + lag(w, 1)^2\n"), "",
       "config.yaml:14:10: cost.stage: column 11 of the expression: expected a state or a control "
       "as the first argument of lag(), found the unknown name 'w'"},
      {"expression cost: a state lag beyond a built-in model's window", "solve",
       Sub(kBase,
           "  state_weight: 1\n  control_weight: [0.1, 0.2]\n  terminal_weight: [1, 1, 1, 1]\n",
           "  type: expression\n  stage: x1^2 + lag(x1, 2)^2 + lag(x2, 3)^2 + u1^2\n"),
       "",
       "config.yaml:9:10: cost.stage: column 23 of the expression: expected a lag of at most 2 "
       "steps (the model's window), found lag 3 of the state 'x2'; a built-in model's window is "
       "its own delay"},
      {"expression cost: a past control on a built-in model", "solve",
       Sub(kBase,
           "  state_weight: 1\n  control_weight: [0.1, 0.2]\n  terminal_weight: [1, 1, 1, 1]\n",
           "  type: expression\n  stage: x1^2 + (u1 - lag(u1, 1))^2\n"),
       "",
       "config.yaml:9:10: cost.stage: column 14 of the expression: expected a state (a built-in "
       "model carries no past controls), found lag 1 of the control 'u1'; write the model as type "
       "ode or discrete to penalise past controls"},
      {"expression cost: a list as the stage", "solve",
       Sub(kOde, kQuadraticCost, "  type: expression\n  stage: [x]\n"), "",
       "config.yaml:14:10: cost.stage: expected a string, found a list of 1 entry"},
      {"expression cost: x1 on a named model", "solve",
       Sub(kOde, kQuadraticCost, "  type: expression\n  stage: x1^2\n"), "",
       "config.yaml:14:10: cost.stage: column 1 of the expression: expected a state, control, "
       "parameter, t or pi, found "
       "the unknown name 'x1'"},
      // Strings that are not UTF-8 (found by tests/fuzz): they passed, and writing them into
      // result.json or the weights file failed with exit 1 after the whole solve or training.
      {"output directory not UTF-8", "solve",
       b + "output: {directory: \"out/\xe9"
           "t\"}\n",
       "", "output.directory: expected UTF-8 text"},
      {"controls file name not UTF-8", "solve", b + "initial_controls: {file: \"u\xff.csv\"}\n", "",
       "initial_controls.file: expected UTF-8 text"},
      {"weights path not UTF-8", "train",
       Sub(kTrainBase, "weights: out/pendulum_rnn_tiny.json", "weights: \"w\xd1.json\""), "",
       "output.weights: expected UTF-8 text"},
  };
}

}  // namespace

TEST_CASE("every bad input exits 2, names the key on stderr and writes nothing") {
  static Policies policies;  // solved once for the whole table
  const auto cases = Cases();
  REQUIRE(cases.size() >= 40);
  for (const auto& c : cases) {
    SECTION(c.name) {
      cli::TempDir tmp;
      const fs::path in = tmp.path / "in", out_parent = tmp.path / "o";
      fs::create_directories(in);
      fs::create_directories(out_parent);
      for (const auto& [name, text] : c.inputs) cli::Write(in / name, text);
      auto fill = [&](std::string text) {
        text = SubAll(text, "@IN@", in.string());
        text = SubAll(text, "@POLICY_N@", policies.wrong_n);
        text = SubAll(text, "@POLICY_M@", policies.wrong_m);
        text = SubAll(text, "@POLICY_SHORT@", policies.short_horizon);
        text = SubAll(text, "@POLICY_DUP_MESSAGE@", policies.duplicate_message);
        text = SubAll(text, "@POLICY_DUP@", policies.duplicate);
        text = SubAll(text, "@POLICY_BLOCK@", policies.missing_block);
        text = SubAll(text, "@CFG@", (tmp.path / "config.yaml").string());
        return SubAll(text, "@POLICY@", policies.good);
      };
      // "@DIR@": the config path is a directory (it once read as an empty config).
      const fs::path config = c.yaml == "@DIR@" ? in : tmp.path / "config.yaml",
                     err = tmp.path / "stderr.txt";
      if (c.yaml != "@DIR@") cli::Write(config, fill(c.yaml));
      const fs::path out = out_parent / (c.command == "train" ? "weights.json" : "result");
      const int code = cli::Run(
          c.command + " " + config.string() + " -q -o " + out.string() + " " + fill(c.args),
          err.string());
      const std::string message = cli::Read(err);
      INFO("stderr:\n" << message);
      CHECK(code == 2);
      CHECK_THAT(message, Catch::Contains(fill(c.expected)));
      if (!c.pattern.empty()) CHECK(std::regex_search(message, std::regex(c.pattern)));
      // Nothing at the output path and nothing staged beside it.
      CHECK(fs::is_empty(out_parent));
    }
  }
}

TEST_CASE(
    "a weights file whose recorded plant leads back to it exits 2 naming the files, and the "
    "nesting is bounded") {
  // The recorded plant (observation.plant) is read back through the model registry; an rnn
  // plant naming the file itself (or A -> B -> A) recursed until the stack overflowed.
  const std::string weights = cli::Read(cli::kSource + "/data/pendulum_rnn.json");
  const std::string config = cli::Read(cli::Config("pendulum_rnn_swingup.yaml"));
  cli::TempDir tmp;
  const auto name = [&](const std::string& file) { return (tmp.path / file).string(); };
  // The weights file name, recording an rnn plant whose weights are plant ("": none).
  const auto write = [&](const std::string& file, const std::string& plant) {
    cli::Write(name(file),
               plant.empty()
                   ? weights
                   : Sub(weights, "\"kind\": \"pendulum\",",
                         "\"kind\": \"pendulum\", \"plant\": {\"type\": \"rnn\", \"weights\": \"" +
                             name(plant) + "\"},"));
  };
  const auto run = [&](const std::string& file) {
    cli::Write(name("c.yaml"),
               Sub(config, "weights: data/pendulum_rnn.json", "weights: " + name(file)));
    const int code = cli::Run("solve " + name("c.yaml") + " -q -o " + name("out"), name("err.txt"));
    CHECK_FALSE(fs::exists(name("out")));
    return std::make_pair(code, cli::Read(name("err.txt")));
  };
  SECTION("a file that names itself") {
    write("self.json", "self.json");
    const auto [code, message] = run("self.json");
    INFO(message);
    CHECK(code == 2);
    CHECK_THAT(message,
               Catch::Contains(
                   "observation.plant.weights: expected a plant that is not the network itself, "
                   "found a cycle of weights files, each recording the next as its plant "
                   "(observation.plant): " +
                   name("self.json") + " -> " + name("self.json")));
  }
  SECTION("a two-file cycle") {
    write("a.json", "b.json");
    write("b.json", "a.json");
    const auto [code, message] = run("a.json");
    INFO(message);
    CHECK(code == 2);
    CHECK_THAT(message, Catch::Contains("cannot use the weights file " + name("b.json")));
    CHECK_THAT(message,
               Catch::Contains(name("a.json") + " -> " + name("b.json") + " -> " + name("a.json")));
  }
  SECTION("a chain of 17 distinct files, one more than the bound") {
    for (int i = 0; i < 17; ++i)
      write("w" + std::to_string(i) + ".json", "w" + std::to_string(i + 1) + ".json");
    write("w17.json", "");
    const auto [code, message] = run("w0.json");
    INFO(message);
    CHECK(code == 2);
    CHECK_THAT(
        message,
        Catch::Contains("expected at most 16 weights files nested through their recorded plants "
                        "(observation.plant), found more: " +
                        name("w0.json") + " -> "));
    CHECK_THAT(message, Catch::Contains(name("w15.json") + " -> " + name("w16.json")));
  }
  SECTION("a chain within the bound is read") {
    write("v0.json", "v1.json");
    write("v1.json", "");
    cli::Write(name("c.yaml"),
               Sub(config, "weights: data/pendulum_rnn.json", "weights: " + name("v0.json")));
    CHECK(cli::Run("check " + name("c.yaml") + " -q") == 0);
  }
}
