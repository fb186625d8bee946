// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/config/problem_config.hpp"

#include <cmath>
#include <filesystem>
#include <limits>

#include "ddpd/config/config_document.hpp"
#include "ddpd/config/constraints_config.hpp"
#include "ddpd/config/registry/cost_types/expression.hpp"
#include "ddpd/config/yaml_reader.hpp"

namespace ddpd::io {
namespace {

constexpr long long kMaxHorizon = 10'000'000;

// Reads initial_state / initial_history of map (the problem root or simulation.plant) into
// history, for the model in model_config. For an rnn model, leaving both out means at_rest.
void ReadInitialHistory(MapReader& map, const ModelConfig& model_config, bool dims_known,
                        bool delay_known, Matrix& history, bool& constant, bool required = true) {
  const int n = model_config.state_dim, blocks = model_config.delay_steps + 1;
  const bool has_state = map.Has("initial_state"), has_history = map.Has("initial_history");
  if (has_state && has_history) {
    map.log().Add(map.Get("initial_history"), map.PathOf("initial_history"),
                  "give either initial_state or initial_history, not both");
    return;
  }
  const bool at_rest_given = has_state && map.Get("initial_state").IsScalar() &&
                             map.Get("initial_state").Scalar() == "at_rest";
  const bool rest_is_default = RestIsDefaultHistory(model_config);
  if (at_rest_given || (!has_state && !has_history && rest_is_default)) {
    constant = true;
    if (!dims_known || !model_config.spec) return;
    const std::string why = RestHistory(model_config, history);
    // Left out on a plant (required = false), the plant may still inherit the problem's history.
    if (!why.empty() && (at_rest_given || required))
      map.log().Add(at_rest_given ? map.Get("initial_state") : map.node(),
                    map.PathOf("initial_state"),
                    at_rest_given ? why : "missing required key: " + why);
    return;
  }
  if (!has_state && !has_history) {
    if (required)
      map.log().Add(map.node(), map.PathOf("initial_state"),
                    "missing required key (expected initial_state: n numbers, or "
                    "initial_history: k+1 states, newest first)");
    return;
  }
  if (!dims_known) return;
  if (has_state) {
    const auto x0 = ReadVector(map.log(), map.Get("initial_state"), map.PathOf("initial_state"), n);
    if (x0) history = x0->replicate(1, blocks);
    constant = true;
    return;
  }
  if (!delay_known) return;
  const YAML::Node node = map.Get("initial_history");
  if (!node.IsSequence() || static_cast<int>(node.size()) != blocks) {
    map.log().Add(node, map.PathOf("initial_history"),
                  "expected k+1 = " + std::to_string(blocks) + " states (newest first), found " +
                      Describe(node));
    return;
  }
  const auto rows = ReadMatrix(map.log(), node, map.PathOf("initial_history"), blocks, n);
  if (rows) history = rows->transpose();
  constant = false;
}

// The scalar at keys below root, if there is one (never inserts).
YAML::Node ScalarAt(const YAML::Node& root, std::initializer_list<const char*> keys) {
  YAML::Node node;
  node.reset(root);
  for (const char* key : keys) {
    if (!node.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
    const YAML::Node next = static_cast<const YAML::Node&>(node)[key];
    if (!next.IsDefined()) return YAML::Node(YAML::NodeType::Undefined);
    node.reset(next);
  }
  return node.IsScalar() ? node : YAML::Node(YAML::NodeType::Undefined);
}

// paths_relative_to: config_file: every relative input path of the document is made relative to
// the working directory by prefixing base, the config file's directory (its node, and so its
// position in the file, is kept).
void RebaseInputPaths(YAML::Node& document, const std::filesystem::path& base) {
  if (base.empty()) return;
  for (const auto& keys : std::initializer_list<std::initializer_list<const char*>>{
           {"model", "weights"},
           {"simulation", "plant", "model", "weights"},
           {"mpc", "plant", "model", "weights"},
           {"initial_controls", "file"},
           {"initial_control_history", "file"}}) {
    YAML::Node node = ScalarAt(document, keys);
    if (!node.IsDefined() || node.Scalar().empty()) continue;
    const std::filesystem::path path(node.Scalar());
    if (path.is_relative()) node = (base / path).lexically_normal().string();
  }
}

void ReadSolver(MapReader& solver, SolverOptions& options) {
  if (auto method = solver.Choice("method", kMethodNames, false)) options.method = *method;
  if (auto backend = solver.Choice("backend", kBackendNames, false)) options.backend = *backend;
  if (auto iterations = solver.Integer("max_iterations", false)) {
    if (*iterations < 0 || *iterations > 1'000'000)
      solver.log().Add(solver.Get("max_iterations"), solver.PathOf("max_iterations"),
                       "expected an integer in 0..1000000, found " + std::to_string(*iterations));
    else
      options.max_iterations = static_cast<int>(*iterations);
  }
  options.time_limit = solver.Number("time_limit", options.time_limit);
  options.cost_tolerance = solver.Number("cost_tolerance", options.cost_tolerance);
  options.step_tolerance = solver.Number("step_tolerance", options.step_tolerance);
  options.kkt_tolerance = solver.Number("kkt_tolerance", options.kkt_tolerance);
  options.stationarity_tolerance =
      solver.Number("stationarity_tolerance", options.stationarity_tolerance);

  MapReader line_search = solver.Map("line_search");
  auto& ls = options.line_search;
  if (auto type = line_search.Choice("type", kLineSearchTypeNames, false)) ls.type = *type;
  if (ls.type == LineSearchType::kFixed) {
    ls.alpha = line_search.Number("alpha", ls.alpha);  // default 0.4, the paper's step
  } else {
    if (line_search.Has("alphas")) {
      auto alphas = ReadVector(line_search.log(), line_search.Get("alphas"),
                               line_search.PathOf("alphas"), -1);
      if (alphas) ls.alphas.assign(alphas->data(), alphas->data() + alphas->size());
    }
    ls.min_reduction_ratio = line_search.Number("min_reduction_ratio", ls.min_reduction_ratio);
    ls.max_alpha = line_search.Number("max_alpha", ls.max_alpha);
  }
  line_search.Finish();

  MapReader regularization = solver.Map("regularization");
  auto& reg = options.regularization;
  if (auto type = regularization.Choice("type", kRegularizationTypeNames, false)) reg.type = *type;
  reg.initial = regularization.Number("initial", reg.initial);
  reg.factor = regularization.Number("factor", reg.factor);
  reg.min = regularization.Number("min", reg.min);
  reg.max = regularization.Number("max", reg.max);
  if (auto fallback =
          regularization.Choice("gauss_newton_fallback", kGaussNewtonFallbackNames, false))
    reg.gauss_newton_fallback = *fallback;
  regularization.Finish();

  MapReader constraints = solver.Map("constraints");
  auto& con = options.constraints;
  con.tolerance = constraints.Number("tolerance", con.tolerance);
  con.initial_penalty = constraints.Number("initial_penalty", con.initial_penalty);
  con.penalty_factor = constraints.Number("penalty_factor", con.penalty_factor);
  con.max_penalty = constraints.Number("max_penalty", con.max_penalty);
  con.max_outer =
      static_cast<int>(IntegerIn(constraints, "max_outer", con.max_outer, 1, 1'000'000));
  con.violation_ratio = constraints.Number("violation_ratio", con.violation_ratio);
  constraints.Finish();
  solver.Finish();

  // Range rules live with the options (SolverOptions::Issues); report them against the file.
  for (const auto& issue : options.Issues()) {
    const std::string& f = issue.field;
    MapReader& owner = f.rfind("line_search.", 0) == 0      ? line_search
                       : f.rfind("regularization.", 0) == 0 ? regularization
                       : f.rfind("constraints.", 0) == 0    ? constraints
                                                            : solver;
    const std::string key = f.substr(f.find('.') == std::string::npos ? 0 : f.find('.') + 1);
    const YAML::Node at = owner.Has(key) ? owner.Get(key) : owner.node();
    solver.log().Add(at, "solver." + f,
                     "expected " + issue.expected + ", found " + DescribeNumber(issue.found));
  }
}

void ReadInitialControls(MapReader& root, ProblemConfig& config, bool sized) {
  auto& ic = config.initial_controls;
  if (!root.Has("initial_controls")) return;
  const YAML::Node node = root.Get("initial_controls");
  if (node.IsScalar()) {
    if (node.Scalar() == "zeros") return;
    root.log().Add(
        node, "initial_controls",
        "expected 'zeros', a list of m numbers or {file: path.csv}, found " + Describe(node));
  } else if (node.IsSequence()) {
    ic.kind = InitialControlsConfig::Kind::kConstant;
    if (!sized) return;
    auto constant = ReadVector(root.log(), node, "initial_controls", config.model.control_dim);
    if (constant) ic.constant = *constant;
  } else {
    MapReader file(root.log(), node, "initial_controls");
    if (auto path = file.String("file", true)) {
      ic.kind = InitialControlsConfig::Kind::kFile;
      ic.file = *path;
    }
    file.Finish();
  }
}

std::optional<std::vector<int>> ReadIndexList(MapReader& map, const std::string& key, int first,
                                              int last, const std::string& what) {
  if (!map.Has(key)) return std::nullopt;
  const auto values = ReadVector(map.log(), map.Get(key), map.PathOf(key), -1);
  if (!values) return std::nullopt;
  std::vector<int> indices;
  for (double v : *values) {
    if (v != std::round(v) || v < first || v > last) {
      map.log().Add(map.Get(key), map.PathOf(key),
                    "expected " + what + " (integers " + std::to_string(first) + ".." +
                        std::to_string(last) + "), found " + DescribeNumber(v));
      return std::nullopt;
    }
    indices.push_back(static_cast<int>(v));
  }
  return indices;
}

// The plant: subsection of simulation: or mpc: (model mismatch): its model (default the
// problem's) and its initial window (default the problem's, where it fits).
void ReadPlant(MapReader& parent, ProblemConfig& config, bool dims_known, bool delay_known,
               bool& has_plant, ModelConfig& plant_model, Matrix& plant_history) {
  MapReader plant = parent.Map("plant");
  if (parent.Has("plant")) {
    has_plant = true;
    ModelSizesKnown plant_known;
    if (plant.Has("model")) {
      MapReader model = plant.Map("model");
      plant_model.cost_texts = config.model.cost_texts;  // the plant carries the cost's lags too
      plant_known = ReadModelSection(model, plant_model);
      model.Finish();
    } else {  // plant.model defaults to the problem's model (e.g. only another initial_history)
      plant_model = config.model;
      plant_known = {dims_known, delay_known};
    }
    const bool plant_delay = plant_known.delay;
    bool constant = true;
    ReadInitialHistory(plant, plant_model, plant_known.dims, plant_delay, plant_history, constant,
                       false);
    const bool given = plant.Has("initial_state") || plant.Has("initial_history");
    if (!given && plant_delay && config.initial_history.size() > 0) {
      // Inherit the problem's history: a constant one fits any delay, a full one only the same k.
      if (config.constant_history && config.model.state_dim == plant_model.state_dim)
        plant_history = config.initial_history.col(0).replicate(1, plant_model.delay_steps + 1);
      else if (config.initial_history.cols() == plant_model.delay_steps + 1 &&
               config.model.state_dim == plant_model.state_dim)
        plant_history = config.initial_history;
      else if (RestIsDefaultHistory(plant_model) && plant_history.size() > 0) {
        // a plant whose default is its rest window (a network) keeps it (set by ReadInitialHistory)
      } else
        plant.log().Add(
            plant.node(), plant.PathOf("initial_state"),
            "missing required key: the problem's initial_history does not fit this plant's "
            "delay; give initial_state or initial_history for the plant");
    }
  } else if (const auto recorded = RecordedPlant(config.model)) {
    // A network made by `ddpd train` records the plant its data came from: simulate and mpc
    // drive that plant from its rest state, with no plant keys.
    Matrix rest;
    if (recorded->spec && RestHistory(*recorded, rest).empty()) {
      has_plant = true;
      plant_model = *recorded;
      plant_history = rest;
    }
  }
  plant.Finish();
}

// observer: one of choices (fallback when not given), and its kalman: section (only with
// observer: kalman). Returns the observer's name.
std::string ReadObserver(MapReader& section, const std::vector<std::string>& choices,
                         const std::string& fallback, NetworkObserverSettings& settings) {
  std::string name = fallback;
  if (auto observer = section.Choice("observer", choices, false)) name = *observer;
  settings.correction =
      name == "kalman" ? ObserverCorrection::kKalman : ObserverCorrection::kReplace;
  if (!section.Has("kalman")) return name;
  MapReader kalman = section.Map("kalman");
  if (name != "kalman")
    section.log().Add(
        section.Get("kalman"), section.PathOf("kalman"),
        "expected no kalman section: it tunes observer: kalman, and the observer is " + name);
  KalmanNoise& q = settings.noise;
  q.hidden_process = NumberIn(kalman, "hidden_process_noise", q.hidden_process, 0.0, false);
  q.visible_process = NumberIn(kalman, "visible_process_noise", q.visible_process, 0.0, false);
  q.measurement = NumberIn(kalman, "measurement_noise", q.measurement, 0.0, true);
  q.initial = NumberIn(kalman, "initial_variance", q.initial, 0.0, false);
  kalman.Finish();
  return name;
}

void ReadSimulation(MapReader& sim, ProblemConfig& config, bool dims_known, bool delay_known) {
  SimulationConfig& s = config.simulation;
  SimulationOptions& run = s.monte_carlo;
  s.present = true;
  if (auto samples = sim.Integer("samples", false)) {
    if (*samples < 1 || *samples > 10'000'000)
      sim.log().Add(sim.Get("samples"), sim.PathOf("samples"),
                    "expected an integer in 1..10000000, found " + std::to_string(*samples));
    else
      run.samples = static_cast<int>(*samples);
  }
  if (auto seed = sim.Integer("seed", false)) {
    if (*seed < 0)
      sim.log().Add(sim.Get("seed"), sim.PathOf("seed"),
                    "expected an integer >= 0, found " + std::to_string(*seed));
    else
      run.seed = static_cast<uint64_t>(*seed);
  }
  run.noise_sigma = sim.Number("noise", 0.0);
  if (run.noise_sigma < 0)
    sim.log().Add(sim.Get("noise"), sim.PathOf("noise"),
                  "expected a noise level sigma >= 0, found " + DescribeNumber(run.noise_sigma));
  run.divergence_bound = sim.Number("divergence_bound", run.divergence_bound);
  if (!(run.divergence_bound > 0))
    sim.log().Add(sim.Get("divergence_bound"), sim.PathOf("divergence_bound"),
                  "expected a number > 0, found " + DescribeNumber(run.divergence_bound));
  if (auto threads = sim.Integer("threads", false)) {
    if (*threads < 0 || *threads > 1024)
      sim.log().Add(sim.Get("threads"), sim.PathOf("threads"),
                    "expected an integer in 0..1024 (0: all cores)");
    else
      run.threads = static_cast<int>(*threads);
  }

  if (auto saturate = sim.Choice("saturate", {"true", "false"}, false))
    s.saturate = *saturate == "true";
  if (ReadObserver(sim, {"none", "network", "kalman"}, "none", s.observer_settings) != "none")
    s.network_observer = true;
  using Mode = FeedbackSelection::Mode;
  const YAML::Node feedback = sim.Get("feedback");
  if (!sim.Has("feedback")) {
    s.feedback.mode = Mode::kAll;
  } else if (feedback.IsScalar()) {
    if (feedback.Scalar() == "none" || feedback.Scalar() == "all")
      s.feedback.mode = feedback.Scalar() == "none" ? Mode::kNone : Mode::kAll;
    else
      sim.log().Add(
          feedback, sim.PathOf("feedback"),
          "expected none, all or {blocks: [...], states: [...]}, found " + Describe(feedback));
  } else {
    MapReader selection(sim.log(), feedback, sim.PathOf("feedback"));
    s.feedback.mode = Mode::kSelected;
    // Blocks are delay indices j (0 = current time); states are 1-based like x1..xn.
    const int n = dims_known ? config.model.state_dim : 1'000'000;
    if (auto blocks = ReadIndexList(selection, "blocks", 0, 1'000'000, "delay blocks j")) {
      s.feedback.all_blocks = false;
      s.feedback.blocks = *blocks;
    }
    if (auto states = ReadIndexList(selection, "states", 1, n, "state components")) {
      s.feedback.all_states = false;
      for (int c : *states) s.feedback.states.push_back(c - 1);
    }
    selection.Finish();
  }

  ReadPlant(sim, config, dims_known, delay_known, s.has_plant, s.plant_model, s.plant_history);
  sim.Finish();
}

void ReadMpc(MapReader& section, ProblemConfig& config, bool dims_known, bool delay_known) {
  MpcConfig& c = config.mpc;
  RecedingHorizonOptions& r = c.receding_horizon;
  c.present = true;
  const int horizon = config.horizon > 0 ? config.horizon : 1;
  r.steps = static_cast<int>(IntegerIn(section, "steps", horizon, 1, kMaxHorizon));
  r.horizon = static_cast<int>(IntegerIn(section, "horizon", horizon, 1, kMaxHorizon));
  if (auto shrinking = section.Choice("shrinking", {"true", "false"}, false))
    r.shrinking = *shrinking == "true";
  // Between re-solves the last plan runs with its gains: it must reach the next re-solve.
  r.resolve_every = static_cast<int>(IntegerIn(section, "resolve_every", r.resolve_every, 1,
                                               r.shrinking ? kMaxHorizon : r.horizon,
                                               r.shrinking ? "" : " (at most mpc.horizon)"));
  r.max_iterations =
      static_cast<int>(IntegerIn(section, "max_iterations", r.max_iterations, 0, 1'000'000));
  r.samples = static_cast<int>(IntegerIn(section, "samples", r.samples, 1, 10'000'000));
  r.seed = static_cast<uint64_t>(
      IntegerIn(section, "seed", 0, 0, std::numeric_limits<long long>::max()));
  r.noise_sigma = NumberIn(section, "noise", 0.0, 0.0, false);
  r.divergence_bound = NumberIn(section, "divergence_bound", r.divergence_bound, 0.0, true);
  r.threads =
      static_cast<int>(IntegerIn(section, "threads", r.threads, 0, 1024, " (0: all cores)"));
  c.observer_given = section.Has("observer") || section.Has("kalman");
  ReadObserver(section, {"network", "kalman"}, "network", c.observer_settings);
  ReadPlant(section, config, dims_known, delay_known, c.has_plant, c.plant_model, c.plant_history);
  section.Finish();
}

}  // namespace

ProblemConfig ParseProblemConfig(const std::string& yaml_text, const std::string& source,
                                 const std::vector<Override>& overrides) {
  IssueLog log(source);
  YAML::Node document = ParseDocument(
      yaml_text, source, overrides, log,
      "the file is empty; expected a mapping with model, horizon, cost, ... (see docs/config.md)");
  ProblemConfig config;
  config.source = source;
  MapReader root(log, document, "");
  // Before anything reads a file: the base of relative input paths.
  if (root.Choice("paths_relative_to", {"working_directory", "config_file"}, false) ==
      "config_file")
    RebaseInputPaths(document, std::filesystem::path(source).parent_path());
  MapReader model = root.Map("model");
  if (!root.Has("model"))
    log.Add(document, "model",
            "missing required key (expected a mapping with type: " + ModelTypeList() + ")");
  // The lags an expression cost or a constraint reads, for the model to carry (before it
  // compiles).
  if (document.IsMap()) {
    std::vector<std::string> constraint_texts;
    for (const auto& entry : document) {
      if (entry.first.IsScalar() && entry.first.Scalar() == "cost")
        config.model.cost_texts = ExpressionCostTexts(entry.second);
      if (entry.first.IsScalar() && entry.first.Scalar() == "constraints")
        constraint_texts = ConstraintTexts(entry.second);
    }
    config.model.cost_texts.insert(config.model.cost_texts.end(), constraint_texts.begin(),
                                   constraint_texts.end());
  }
  const ModelSizesKnown known = ReadModelSection(model, config.model);
  model.Finish();
  const bool sized = known.dims, delay_known = known.delay;

  if (auto horizon = root.Integer("horizon", true)) {
    if (*horizon < 1 || *horizon > kMaxHorizon)
      log.Add(root.Get("horizon"), "horizon",
              "expected an integer in 1.." + std::to_string(kMaxHorizon) + ", found " +
                  std::to_string(*horizon));
    else
      config.horizon = static_cast<int>(*horizon);
  }
  ReadInitialHistory(root, config.model, sized, delay_known, config.initial_history,
                     config.constant_history);
  MapReader cost = root.Map("cost");
  if (!root.Has("cost"))
    log.Add(document, "cost",
            "missing required key (expected state_weight, control_weight, terminal_weight)");
  else
    ReadCostSection(cost, config.model, sized, config.cost);
  cost.Finish();
  MapReader solver = root.Map("solver");
  ReadSolver(solver, config.solver);
  ReadInitialControls(root, config, sized);
  ReadControlHistory(root, config.model, sized, config.initial_control_history);
  ReadConstraints(root, config.model, sized, config.control_bounds, config.constraints);
  if (root.Has("simulation")) {
    MapReader simulation = root.Map("simulation");
    ReadSimulation(simulation, config, sized, delay_known);
  }
  if (root.Has("mpc")) {
    MapReader mpc = root.Map("mpc");
    ReadMpc(mpc, config, sized, delay_known);
  }
  if (root.Has("limits")) {
    MapReader limits = root.Map("limits");
    config.memory_limit = limits.ByteSize("memory");
    limits.Finish();
  }
  MapReader output = root.Map("output");
  config.output.directory = output.String("directory", false)
                                .value_or("out/" + std::filesystem::path(source).stem().string());
  if (config.output.directory.empty())
    log.Add(output.Get("directory"), "output.directory",
            "expected a directory path, found an empty string");
  if (auto format = output.Choice("format", {"json", "csv", "both"}, false))
    config.output.format = *format;
  if (auto timings = output.Choice("timings", {"true", "false"}, false))
    config.output.timings = *timings == "true";
  output.Finish();
  root.Finish();
  if (!log.empty()) throw ConfigError(log.issues());
  config.locations = log.locations();
  return config;
}

std::string ProblemConfig::Where(const std::string& key) const {
  for (std::string at = key; !at.empty();) {
    if (const auto found = locations.find(at); found != locations.end()) return found->second;
    const std::size_t cut = at.find_last_of(".[");
    at = cut == std::string::npos ? "" : at.substr(0, cut);
  }
  return source;
}

std::vector<std::pair<std::string, std::string>> InputFiles(const ProblemConfig& config) {
  std::vector<std::pair<std::string, std::string>> files{{"config", config.source}};
  if (config.initial_controls.kind == InitialControlsConfig::Kind::kFile)
    files.emplace_back("initial controls file", config.initial_controls.file);
  if (config.initial_control_history.kind == ControlHistoryConfig::Kind::kFile)
    files.emplace_back("initial control history file", config.initial_control_history.file);
  const auto add = [&files](const ModelConfig& model, const std::string& kind) {
    for (auto& file : ModelInputFiles(model, kind)) files.push_back(std::move(file));
  };
  add(config.model, "weights file");
  if (config.mpc.has_plant) add(config.mpc.plant_model, "plant weights file");
  if (config.simulation.has_plant) add(config.simulation.plant_model, "plant weights file");
  return files;
}

ProblemConfig LoadProblemConfig(const std::string& path, const std::vector<Override>& overrides) {
  return ParseProblemConfig(ReadConfigText(path), path, overrides);
}

namespace {
nlohmann::json HistoryJson(const Matrix& history) {  // newest first, as in the config
  nlohmann::json rows = nlohmann::json::array();
  for (Eigen::Index j = 0; j < history.cols(); ++j)
    rows.push_back(
        std::vector<double>(history.col(j).data(), history.col(j).data() + history.rows()));
  return rows;
}

}  // namespace

nlohmann::json ToJson(const FeedbackSelection& f) {
  using Mode = FeedbackSelection::Mode;
  if (f.mode != Mode::kSelected) return f.mode == Mode::kNone ? "none" : "all";
  nlohmann::json selection = nlohmann::json::object();
  selection["blocks"] = f.all_blocks ? nlohmann::json("all") : nlohmann::json(f.blocks);
  std::vector<int> states;
  for (int c : f.states) states.push_back(c + 1);
  selection["states"] = f.all_states ? nlohmann::json("all") : nlohmann::json(states);
  return selection;
}

std::string RecordedInputPath(const std::string& path, const std::string& directory) {
  namespace fs = std::filesystem;
  if (path.empty()) return path;
  std::error_code error;
  const fs::path file = fs::weakly_canonical(fs::absolute(path, error), error);
  if (error) return path;
  const fs::path home = fs::weakly_canonical(fs::absolute(directory, error), error);
  if (error) return path;
  // No directory in common but the root: "../../../home/..." would say no more than the
  // absolute path and depend on how deep the directory is.
  auto f = file.begin(), h = home.begin();
  if (f == file.end() || h == home.end() || *f != *h || ++f == file.end() || ++h == home.end() ||
      *f != *h)
    return file.string();
  const fs::path relative = file.lexically_relative(home);
  return relative.empty() ? file.string() : relative.string();
}

nlohmann::json ProblemJson(const ProblemConfig& config) { return ModelDerivedJson(config.model); }

nlohmann::json ToJson(const ProblemConfig& c, const std::string& written_to) {
  using nlohmann::json;
  const PathMap map =
      written_to.empty() ? PathMap() : PathMap([&written_to](const std::string& path) {
        return RecordedInputPath(path, written_to);
      });
  const json model = ToJson(c.model, map);
  const json history = HistoryJson(c.initial_history);
  const auto& s = c.solver;
  json line_search = {{"type", ToString(s.line_search.type)}};
  if (s.line_search.type == LineSearchType::kFixed) {
    line_search["alpha"] = s.line_search.alpha;
  } else {
    line_search["alphas"] = s.line_search.alphas;
    line_search["min_reduction_ratio"] = s.line_search.min_reduction_ratio;
    line_search["max_alpha"] = s.line_search.max_alpha;
  }
  json initial_controls;
  switch (c.initial_controls.kind) {
    case InitialControlsConfig::Kind::kZeros:
      initial_controls = "zeros";
      break;
    case InitialControlsConfig::Kind::kConstant: {
      const Vector& u = c.initial_controls.constant;
      initial_controls = std::vector<double>(u.data(), u.data() + u.size());
      break;
    }
    case InitialControlsConfig::Kind::kFile:
      initial_controls = {{"file", map ? map(c.initial_controls.file) : c.initial_controls.file}};
      break;
  }
  json result = {
      {"model", model},
      {"initial_history", history},
      {"horizon", c.horizon},
      {"cost", c.cost.spec ? c.cost.spec->ToJson(c.model) : nlohmann::json()},
      {"solver",
       {{"method", ToString(s.method)},
        {"backend", ToString(s.backend)},
        {"max_iterations", s.max_iterations},
        {"cost_tolerance", s.cost_tolerance},
        {"step_tolerance", s.step_tolerance},
        {"kkt_tolerance", s.kkt_tolerance},
        {"stationarity_tolerance", s.stationarity_tolerance},
        {"line_search", line_search},
        {"regularization",
         {{"type", ToString(s.regularization.type)},
          {"initial", s.regularization.initial},
          {"factor", s.regularization.factor},
          {"min", s.regularization.min},
          {"max", s.regularization.max},
          {"gauss_newton_fallback", ToString(s.regularization.gauss_newton_fallback)}}}}},
      {"initial_controls", initial_controls},
      {"paths_relative_to", written_to.empty() ? "working_directory" : "config_file"},
      {"output",
       {{"directory", c.output.directory},
        {"format", c.output.format},
        {"timings", c.output.timings}}},
  };
  // Written where it matters (a model that reads past controls, or given): other configs'
  // resolved form stays as it was.
  if (c.initial_control_history.kind != ControlHistoryConfig::Kind::kZeros ||
      LongestControlLag(c.model) > 0)
    result["initial_control_history"] = ToJson(c.initial_control_history, map);
  if (c.control_bounds.active()) result["constraints"] = ToJson(c.control_bounds);
  if (s.time_limit > 0) result["solver"]["time_limit"] = s.time_limit;  // others stay as they were
  // Only a config with path, terminal or rate constraints writes them and their solver options:
  // every other config's resolved form stays as it was.
  if (c.constraints.any()) {
    if (!result.contains("constraints")) result["constraints"] = json::object();
    AddJson(c.constraints, result["constraints"]);
    const ConstraintOptions& con = s.constraints;
    result["solver"]["constraints"] = {
        {"tolerance", con.tolerance},           {"initial_penalty", con.initial_penalty},
        {"penalty_factor", con.penalty_factor}, {"max_penalty", con.max_penalty},
        {"max_outer", con.max_outer},           {"violation_ratio", con.violation_ratio}};
  }
  if (c.simulation.present) {
    const auto& s = c.simulation;
    const SimulationOptions& run = s.monte_carlo;
    json simulation = {{"samples", run.samples},
                       {"seed", run.seed},
                       {"noise", run.noise_sigma},
                       {"feedback", ToJson(s.feedback)},
                       {"divergence_bound", run.divergence_bound},
                       {"threads", run.threads}};
    if (c.control_bounds.active()) simulation["saturate"] = s.saturate;
    if (s.network_observer) simulation["observer"] = ObserverJson(s.observer_settings);
    if (s.has_plant)
      simulation["plant"] = {{"model", ToJson(s.plant_model, map)},
                             {"initial_history", HistoryJson(s.plant_history)}};
    result["simulation"] = simulation;
  }
  if (c.mpc.present) {
    const auto& p = c.mpc;
    const RecedingHorizonOptions& r = p.receding_horizon;
    json mpc = {{"steps", r.steps},
                {"horizon", r.horizon},
                {"shrinking", r.shrinking},
                {"resolve_every", r.resolve_every},
                {"max_iterations", r.max_iterations},
                {"samples", r.samples},
                {"seed", r.seed},
                {"noise", r.noise_sigma},
                {"divergence_bound", r.divergence_bound},
                {"threads", r.threads}};
    if (p.observer_given) mpc["observer"] = ObserverJson(p.observer_settings);
    if (p.has_plant)
      mpc["plant"] = {{"model", ToJson(p.plant_model, map)},
                      {"initial_history", HistoryJson(p.plant_history)}};
    result["mpc"] = mpc;
  }
  return result;
}

nlohmann::json ObserverJson(const NetworkObserverSettings& settings) {
  if (settings.correction != ObserverCorrection::kKalman) return "network";
  return {{"type", "kalman"},
          {"hidden_process_noise", settings.noise.hidden_process},
          {"visible_process_noise", settings.noise.visible_process},
          {"measurement_noise", settings.noise.measurement},
          {"initial_variance", settings.noise.initial}};
}

}  // namespace ddpd::io
