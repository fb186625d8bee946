#include "ddpd/io/problem_config.hpp"

#include <Eigen/Eigenvalues>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "ddpd/io/rnn_weights_file.hpp"
#include "ddpd/io/config_document.hpp"
#include "ddpd/io/yaml_reader.hpp"
#include "ddpd/models/delayed_rnn.hpp"

namespace ddpd::io {
namespace {

constexpr long long kMaxHorizon = 10'000'000;
constexpr double kMaxDelaySteps = 1'000'000;  // k = delay / dt

std::string Fmt(double v) {
  std::ostringstream out;
  out.precision(12);
  out << v;
  return out.str();
}

// A weight: a scalar (s I), a diagonal list, or a full symmetric PSD matrix.
std::optional<Matrix> ReadWeight(IssueLog& log, const YAML::Node& node, const std::string& key,
                                 int dim) {
  Matrix weight;
  if (node.IsScalar()) {
    const auto s = ReadNumber(log, node, key);
    if (!s) return std::nullopt;
    weight = *s * Matrix::Identity(dim, dim);
  } else if (node.IsSequence() && node.size() > 0 && node[0].IsSequence()) {
    const auto full = ReadMatrix(log, node, key, dim, dim);
    if (!full) return std::nullopt;
    weight = *full;
    const double scale = std::max(1.0, weight.cwiseAbs().maxCoeff());
    if (!weight.isApprox(weight.transpose(), 1e-12) &&
        (weight - weight.transpose()).cwiseAbs().maxCoeff() > 1e-12 * scale) {
      // Name the worst pair, so the entry to fix can be found in a large matrix.
      Eigen::Index r = 0, c = 0;
      (weight - weight.transpose()).cwiseAbs().maxCoeff(&r, &c);
      log.Add(node, key,
              "expected a symmetric matrix, found " + key + "[" + std::to_string(r) + "][" + std::to_string(c) +
                  "] = " + Fmt(weight(r, c)) + " but " + key + "[" + std::to_string(c) + "][" +
                  std::to_string(r) + "] = " + Fmt(weight(c, r)));
      return std::nullopt;
    }
    weight = 0.5 * (weight + weight.transpose());
  } else if (node.IsSequence()) {
    const auto diagonal = ReadVector(log, node, key, dim);
    if (!diagonal) return std::nullopt;
    weight = diagonal->asDiagonal();
  } else {
    log.Add(node, key,
            "expected a scalar, a list of " + std::to_string(dim) + " diagonal entries or a " +
                std::to_string(dim) + " x " + std::to_string(dim) + " matrix, found " + Describe(node));
    return std::nullopt;
  }
  if (dim > 0) {
    const double smallest = Eigen::SelfAdjointEigenSolver<Matrix>(weight, Eigen::EigenvaluesOnly)
                                .eigenvalues()
                                .minCoeff();
    const double scale = std::max(1.0, weight.cwiseAbs().maxCoeff());
    if (smallest < -1e-12 * scale) {
      log.Add(node, key, "expected a positive semidefinite weight, found smallest eigenvalue " +
                             Fmt(smallest));
      return std::nullopt;
    }
  }
  return weight;
}

// model.type rnn: the network comes from the weights file (k, n, m, visible_dim, the
// observation scale); the config may set dt (default: the file's, else 0.02 s) and may repeat
// the delay, which must then be k dt.
void ReadRnnModel(MapReader& model, ModelConfig& m, bool& dims_known, bool& delay_known) {
  constexpr double kDefaultDt = 0.02;  // the paper authors' sampling interval
  bool loaded = false;
  RnnWeightsFile file;
  if (const auto path = model.String("weights", true)) {
    m.weights_path = *path;
    try {
      file = LoadRnnWeightsFile(*path);
      loaded = true;
    } catch (const ConfigError& e) {
      for (const ConfigIssue& issue : e.issues())
        model.log().Add(model.Get("weights"), model.PathOf("weights"),
                        "cannot use the weights file " + issue.location + ": " +
                            (issue.key.empty() ? "" : issue.key + ": ") + issue.message);
    }
  }
  m.dt = model.Number("dt", loaded && file.dt > 0 ? file.dt : kDefaultDt);
  if (!(m.dt > 0))
    model.log().Add(model.Get("dt"), model.PathOf("dt"), "expected a number > 0, found " + Fmt(m.dt));
  const auto delay = model.Number("delay", false);
  if (!loaded) return;
  m.rnn_weights = file.weights;
  m.state_dim = file.weights.state_dim;
  m.control_dim = file.weights.control_dim;
  m.delay_steps = file.weights.delay_steps;
  m.observation_kind = file.observation_kind;
  m.pendulum.observation_scale = file.observation_scale;
  m.pendulum.dt = m.dt;
  m.delay = m.delay_steps * m.dt;
  dims_known = delay_known = true;
  if (delay && m.dt > 0 && std::abs(*delay / m.dt - m.delay_steps) > 1e-9)
    model.log().Add(model.Get("delay"), model.PathOf("delay"),
                    "the network in " + m.weights_path + " has k = " + std::to_string(m.delay_steps) +
                        " delay steps, so delay must be k dt = " + Fmt(m.delay) +
                        " s (or be left out), found " + Fmt(*delay));
}

// model.type pendulum: the true pendulum (k = 0, n = 2, m = 1) with the physics of
// models/pendulum.hpp; every key is optional.
void ReadPendulumModel(MapReader& model, ModelConfig& m, bool& dims_known, bool& delay_known) {
  PendulumParameters& p = m.pendulum;
  auto positive = [&](const char* key, double& value) {
    value = model.Number(key, value);
    if (!(value > 0))
      model.log().Add(model.Get(key), model.PathOf(key), "expected a number > 0, found " + Fmt(value));
  };
  positive("mass", p.mass);
  positive("length", p.length);
  positive("dt", p.dt);
  positive("observation_scale", p.observation_scale);
  p.damping = model.Number("damping", p.damping);
  if (!(p.damping >= 0))
    model.log().Add(model.Get("damping"), model.PathOf("damping"),
                    "expected a number >= 0, found " + Fmt(p.damping));
  p.gravity = model.Number("gravity", p.gravity);
  if (auto substeps = model.Integer("substeps", false)) {
    if (*substeps < 1 || *substeps > 100'000)
      model.log().Add(model.Get("substeps"), model.PathOf("substeps"),
                      "expected an integer in 1..100000, found " + std::to_string(*substeps));
    else
      p.substeps = static_cast<int>(*substeps);
  }
  if (const auto delay = model.Number("delay", false); delay && *delay != 0)
    model.log().Add(model.Get("delay"), model.PathOf("delay"),
                    "the pendulum has no delay (k = 0): leave delay out or set it to 0, found " + Fmt(*delay));
  m.dt = p.dt;
  m.delay = 0;
  m.delay_steps = 0;
  m.state_dim = 2;
  m.control_dim = 1;
  dims_known = delay_known = true;
}

// dims_known: n and m are known (sizes of weights, states, controls can be checked);
// delay_known: k is known too (initial_history can be checked).
void ReadModel(MapReader& model, ProblemConfig& config, bool& dims_known, bool& delay_known) {
  ModelConfig& m = config.model;
  const auto type = model.Choice("type", {"cstr", "linear", "rnn", "pendulum"}, true);
  dims_known = delay_known = false;
  if (!type) {
    // Still mark the keys of every model type as known, so only real typos are reported.
    for (const char* key : {"dt", "delay", "A", "B", "c", "weights", "mass", "length", "damping",
                            "gravity", "substeps", "observation_scale"})
      model.Get(key);
    return;
  }
  m.type = *type;
  if (m.type == "rnn") {
    ReadRnnModel(model, m, dims_known, delay_known);
    return;
  }
  if (m.type == "pendulum") {
    ReadPendulumModel(model, m, dims_known, delay_known);
    return;
  }
  if (m.type == "cstr") {
    m.state_dim = 4;
    m.control_dim = 2;
    dims_known = true;
    const auto dt = model.Number("dt", true);
    const auto delay = model.Number("delay", true);
    if (dt && *dt <= 0)
      model.log().Add(model.Get("dt"), model.PathOf("dt"), "expected a number > 0, found " + Fmt(*dt));
    if (delay && *delay < 0)
      model.log().Add(model.Get("delay"), model.PathOf("delay"),
                      "expected a delay >= 0 (seconds), found " + Fmt(*delay));
    if (dt && delay && *dt > 0 && *delay >= 0) {
      const double steps = *delay / *dt;
      if (steps > kMaxDelaySteps) {
        model.log().Add(model.Get("delay"), model.PathOf("delay"),
                        "expected k = delay / dt of at most " + Fmt(kMaxDelaySteps) + ", found " +
                            Fmt(*delay) + " / " + Fmt(*dt) + " = " + Fmt(steps) +
                            ", which exceeds the limit on k");
      } else if (std::abs(steps - std::round(steps)) > 1e-9) {
        model.log().Add(model.Get("delay"), model.PathOf("delay"),
                        "expected a whole number of time steps: delay / dt = " + Fmt(*delay) +
                            " / " + Fmt(*dt) + " = " + Fmt(steps) + " is not an integer");
      } else {
        m.dt = *dt;
        m.delay = *delay;
        m.delay_steps = static_cast<int>(std::round(steps));
        delay_known = true;
      }
    }
    return;
  }
  // linear
  m.dt = model.Number("dt", 1.0);
  if (!(m.dt > 0))
    model.log().Add(model.Get("dt"), model.PathOf("dt"), "expected a number > 0, found " + Fmt(m.dt));
  const YAML::Node a = model.Get("A");
  if (!model.Has("A")) {
    model.log().Add(model.node(), model.PathOf("A"),
                    "missing required key (expected a list of n x n lag matrices A_0..A_k)");
  } else if (!a.IsSequence() || a.size() == 0 || !a[0].IsSequence() || a[0].size() == 0 ||
             !a[0][0].IsSequence()) {
    model.log().Add(a, model.PathOf("A"),
                    "expected a list of n x n matrices [A_0, A_1, ...], found " + Describe(a));
  } else {
    const int n = static_cast<int>(a[0].size());
    bool ok = true;
    for (size_t j = 0; j < a.size(); ++j) {
      auto lag = ReadMatrix(model.log(), a[j], model.PathOf("A") + "[" + std::to_string(j) + "]", n, n);
      ok = ok && lag.has_value();
      if (lag) m.lag_matrices.push_back(*lag);
    }
    if (ok) {
      m.state_dim = n;
      m.delay_steps = static_cast<int>(a.size()) - 1;
    }
  }
  if (!model.Has("B")) {
    model.log().Add(model.node(), model.PathOf("B"), "missing required key (expected an n x m matrix)");
  } else if (m.state_dim > 0) {
    auto input = ReadMatrix(model.log(), model.Get("B"), model.PathOf("B"), m.state_dim, -1);
    if (input) {
      m.input_matrix = *input;
      m.control_dim = static_cast<int>(input->cols());
    }
  }
  if (model.Has("c") && m.state_dim > 0) {
    auto offset = ReadVector(model.log(), model.Get("c"), model.PathOf("c"), m.state_dim);
    if (offset) m.offset = *offset;
  }
  if (m.offset.size() == 0 && m.state_dim > 0) m.offset = Vector::Zero(m.state_dim);
  m.delay = m.delay_steps * m.dt;
  dims_known = delay_known = m.state_dim > 0 && m.control_dim > 0;
}

// The history `initial_state: at_rest` stands for (n x (k+1)), or "" and an empty history with
// why there is none. pendulum: hanging at rest, (theta, theta_dot) = (0, 0). rnn: the network's
// window at the hanging rest, the convention training uses for every sequence
// (RnnRestHistory): visible = the pendulum observation at theta = 0, i.e. (0, -scale), hidden
// units 0, in all k+1 blocks.
std::string RestHistory(const ModelConfig& model, Matrix& history) {
  if (model.type == "pendulum") {
    history = Matrix::Zero(2, 1);
    return "";
  }
  if (model.type != "rnn")
    return "at_rest is defined for model types rnn and pendulum only; give n numbers";
  if (model.observation_kind != "pendulum")
    return "the network in " + model.weights_path +
           " has no pendulum observation (observation.kind is '" + model.observation_kind +
           "'), so it has no at-rest window; give initial_state (n numbers) or initial_history";
  history = RnnRestHistory(model.rnn_weights, PendulumObservation(model.pendulum, 0.0));
  return "";
}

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
  if (at_rest_given || (!has_state && !has_history && model_config.type == "rnn")) {
    constant = true;
    if (!dims_known) return;
    const std::string why = RestHistory(model_config, history);
    // Left out on a plant (required = false), the plant may still inherit the problem's history.
    if (!why.empty() && (at_rest_given || required))
      map.log().Add(at_rest_given ? map.Get("initial_state") : map.node(), map.PathOf("initial_state"),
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

// cost.type pendulum_angle (models/pendulum_angle_cost.hpp): scalar weights, the target angle
// and where the angle is read from.
void ReadPendulumAngleCost(MapReader& cost, ProblemConfig& config, bool sized) {
  CostConfig& c = config.cost;
  c.type = CostConfig::Type::kPendulumAngle;
  for (auto [key, value] : {std::pair<const char*, double*>{"angle_weight", &c.angle_weight},
                            {"control_weight", &c.angle_control_weight},
                            {"terminal_weight", &c.angle_terminal_weight}}) {
    *value = cost.Number(key, *value);
    if (!(*value >= 0))
      cost.log().Add(cost.Get(key), cost.PathOf(key), "expected a number >= 0, found " + Fmt(*value));
  }
  c.target_angle = cost.Number("target_angle", c.target_angle);
  if (const auto from = cost.Choice("angle_from", {"visible", "state"}, false)) c.angle_from = *from;
  if (!sized) return;
  const ModelConfig& model = config.model;
  const AngleSource source = ResolveAngleSource(c, model, model);
  const YAML::Node at = cost.Has("angle_from") ? cost.Get("angle_from") : cost.node();
  if (source == AngleSource::kVisible && model.type == "pendulum") {
    cost.log().Add(at, cost.PathOf("angle_from"),
                   "the pendulum's state is (theta, theta_dot), not visible coordinates "
                   "(sin theta, -cos theta): use angle_from: state");
  } else if (source == AngleSource::kVisible && model.type == "rnn" &&
             model.rnn_weights.visible_dim < 2) {
    cost.log().Add(at, cost.PathOf("angle_from"),
                   "the angle from the visible coordinates needs visible_dim >= 2, the network in " +
                       model.weights_path + " has " + std::to_string(model.rnn_weights.visible_dim));
  } else if (source == AngleSource::kVisible && model.state_dim < 2) {
    cost.log().Add(at, cost.PathOf("angle_from"),
                   "the angle from visible coordinates needs n >= 2 states, the model has " +
                       std::to_string(model.state_dim));
  } else if (source == AngleSource::kState && model.type == "rnn" &&
             model.observation_kind == "pendulum") {
    cost.log().Add(at, cost.PathOf("angle_from"),
                   "the network's states are the pendulum observation scale (sin theta, -cos theta), "
                   "not theta: use angle_from: visible");
  }
}

void ReadCost(MapReader& cost, ProblemConfig& config, bool sized) {
  CostConfig& c = config.cost;
  if (cost.Has("type")) {
    const auto type = cost.Choice("type", {"quadratic", "pendulum_angle"}, false);
    if (!type) {
      // Mark the keys of both cost types as known, so only real typos are reported.
      for (const char* key : {"state_weight", "control_weight", "terminal_weight", "target", "window",
                              "angle_weight", "target_angle", "angle_from"})
        cost.Get(key);
      return;
    }
    if (*type == "pendulum_angle") {
      ReadPendulumAngleCost(cost, config, sized);
      return;
    }
  }
  const auto window = cost.Choice("window", {"history", "current"}, false);
  c.window = window && *window == "current" ? CostWindow::kCurrent : CostWindow::kHistory;
  const int n = config.model.state_dim, m = config.model.control_dim;
  struct Weight {
    const char* key;
    int dim;
    Matrix* out;
  };
  for (const Weight& w : {Weight{"state_weight", n, &c.state_weight},
                          Weight{"control_weight", m, &c.control_weight},
                          Weight{"terminal_weight", n, &c.terminal_weight}}) {
    if (!cost.Has(w.key)) {
      cost.log().Add(cost.node(), cost.PathOf(w.key),
                     "missing required key (expected a scalar, a diagonal list or a full matrix)");
      continue;
    }
    if (!sized) continue;
    auto weight = ReadWeight(cost.log(), cost.Get(w.key), cost.PathOf(w.key), w.dim);
    if (weight) *w.out = *weight;
  }
  if (sized) c.target = Vector::Zero(n);
  if (cost.Has("target") && sized) {
    auto target = ReadVector(cost.log(), cost.Get("target"), cost.PathOf("target"), n);
    if (target) c.target = *target;
  }
}

void ReadSolver(MapReader& solver, SolverOptions& options) {
  if (auto method = solver.Choice("method", {"ddp", "ilqr"}, false))
    options.method = *method == "ddp" ? Method::kDdp : Method::kIlqr;
  if (auto backend = solver.Choice("backend", {"structured", "dense"}, false))
    options.backend = *backend == "structured" ? Backend::kStructured : Backend::kDense;
  if (auto iterations = solver.Integer("max_iterations", false)) {
    if (*iterations < 0 || *iterations > 1'000'000)
      solver.log().Add(solver.Get("max_iterations"), solver.PathOf("max_iterations"),
                       "expected an integer in 0..1000000, found " + std::to_string(*iterations));
    else
      options.max_iterations = static_cast<int>(*iterations);
  }
  options.cost_tolerance = solver.Number("cost_tolerance", options.cost_tolerance);
  options.step_tolerance = solver.Number("step_tolerance", options.step_tolerance);

  MapReader line_search = solver.Map("line_search");
  auto& ls = options.line_search;
  if (auto type = line_search.Choice("type", {"backtracking", "fixed"}, false))
    ls.type = *type == "fixed" ? LineSearchType::kFixed : LineSearchType::kBacktracking;
  if (ls.type == LineSearchType::kFixed) {
    if (line_search.Has("alpha") || !line_search.node().IsMap())
      ls.alpha = line_search.Number("alpha", ls.alpha);
    else
      line_search.log().Add(line_search.node(), line_search.PathOf("alpha"),
                            "missing required key (expected a step length in (0, 1] for type fixed)");
  } else {
    if (line_search.Has("alphas")) {
      auto alphas = ReadVector(line_search.log(), line_search.Get("alphas"),
                               line_search.PathOf("alphas"), -1);
      if (alphas) ls.alphas.assign(alphas->data(), alphas->data() + alphas->size());
    }
    ls.min_reduction_ratio = line_search.Number("min_reduction_ratio", ls.min_reduction_ratio);
  }
  line_search.Finish();

  MapReader regularization = solver.Map("regularization");
  auto& reg = options.regularization;
  if (auto type = regularization.Choice("type", {"state", "control", "none"}, false))
    reg.type = *type == "state" ? RegularizationType::kState
               : *type == "control" ? RegularizationType::kControl
                                    : RegularizationType::kNone;
  reg.initial = regularization.Number("initial", reg.initial);
  reg.factor = regularization.Number("factor", reg.factor);
  reg.min = regularization.Number("min", reg.min);
  reg.max = regularization.Number("max", reg.max);
  regularization.Finish();
  solver.Finish();

  // Range rules live with the options (SolverOptions::Issues); report them against the file.
  for (const auto& issue : options.Issues()) {
    const std::string& f = issue.field;
    MapReader& owner = f.rfind("line_search.", 0) == 0      ? line_search
                       : f.rfind("regularization.", 0) == 0 ? regularization
                                                            : solver;
    const std::string key = f.substr(f.find('.') == std::string::npos ? 0 : f.find('.') + 1);
    const YAML::Node at = owner.Has(key) ? owner.Get(key) : owner.node();
    solver.log().Add(at, "solver." + f, "expected " + issue.expected + ", found " + Fmt(issue.found));
  }
}

void ReadInitialControls(MapReader& root, ProblemConfig& config, bool sized) {
  auto& ic = config.initial_controls;
  if (!root.Has("initial_controls")) return;
  const YAML::Node node = root.Get("initial_controls");
  if (node.IsScalar()) {
    if (node.Scalar() == "zeros") return;
    root.log().Add(node, "initial_controls",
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
                        std::to_string(last) + "), found " + Fmt(v));
      return std::nullopt;
    }
    indices.push_back(static_cast<int>(v));
  }
  return indices;
}

void ReadSimulation(MapReader& sim, ProblemConfig& config, bool dims_known) {
  SimulationConfig& s = config.simulation;
  s.present = true;
  if (auto samples = sim.Integer("samples", false)) {
    if (*samples < 1 || *samples > 10'000'000)
      sim.log().Add(sim.Get("samples"), sim.PathOf("samples"),
                    "expected an integer in 1..10000000, found " + std::to_string(*samples));
    else
      s.samples = static_cast<int>(*samples);
  }
  if (auto seed = sim.Integer("seed", false)) {
    if (*seed < 0)
      sim.log().Add(sim.Get("seed"), sim.PathOf("seed"), "expected an integer >= 0, found " + std::to_string(*seed));
    else
      s.seed = static_cast<uint64_t>(*seed);
  }
  s.noise = sim.Number("noise", 0.0);
  if (s.noise < 0)
    sim.log().Add(sim.Get("noise"), sim.PathOf("noise"), "expected a noise level sigma >= 0, found " + Fmt(s.noise));
  s.divergence_bound = sim.Number("divergence_bound", s.divergence_bound);
  if (!(s.divergence_bound > 0))
    sim.log().Add(sim.Get("divergence_bound"), sim.PathOf("divergence_bound"),
                  "expected a number > 0, found " + Fmt(s.divergence_bound));
  if (auto threads = sim.Integer("threads", false)) {
    if (*threads < 0 || *threads > 1024)
      sim.log().Add(sim.Get("threads"), sim.PathOf("threads"), "expected an integer in 0..1024 (0: all cores)");
    else
      s.threads = static_cast<int>(*threads);
  }

  using Mode = FeedbackSelection::Mode;
  const YAML::Node feedback = sim.Get("feedback");
  if (!sim.Has("feedback")) {
    s.feedback.mode = Mode::kAll;
  } else if (feedback.IsScalar()) {
    if (feedback.Scalar() == "none" || feedback.Scalar() == "all")
      s.feedback.mode = feedback.Scalar() == "none" ? Mode::kNone : Mode::kAll;
    else
      sim.log().Add(feedback, sim.PathOf("feedback"),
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

  MapReader plant = sim.Map("plant");
  if (sim.Has("plant")) {
    s.has_plant = true;
    MapReader model = plant.Map("model");
    if (!plant.Has("model"))
      plant.log().Add(plant.node(), plant.PathOf("model"), "missing required key (expected a model mapping)");
    ProblemConfig plant_config;
    bool plant_dims = false, plant_delay = false;
    ReadModel(model, plant_config, plant_dims, plant_delay);
    model.Finish();
    s.plant_model = plant_config.model;
    bool constant = true;
    ReadInitialHistory(plant, s.plant_model, plant_dims, plant_delay, s.plant_history, constant, false);
    const bool given = plant.Has("initial_state") || plant.Has("initial_history");
    if (!given && plant_delay && config.initial_history.size() > 0) {
      // Inherit the problem's history: a constant one fits any delay, a full one only the same k.
      if (config.constant_history && config.model.state_dim == s.plant_model.state_dim)
        s.plant_history = config.initial_history.col(0).replicate(1, s.plant_model.delay_steps + 1);
      else if (config.initial_history.cols() == s.plant_model.delay_steps + 1 &&
               config.model.state_dim == s.plant_model.state_dim)
        s.plant_history = config.initial_history;
      else if (s.plant_model.type == "rnn" && s.plant_history.size() > 0) {
        // an rnn plant keeps its own at-rest window (set by ReadInitialHistory)
      } else
        plant.log().Add(plant.node(), plant.PathOf("initial_state"),
                        "missing required key: the problem's initial_history does not fit this plant's "
                        "delay; give initial_state or initial_history for the plant");
    }
  }
  plant.Finish();
  sim.Finish();
}


}  // namespace

AngleSource ResolveAngleSource(const CostConfig& cost, const ModelConfig& problem_model,
                               const ModelConfig& model) {
  if (!cost.angle_from.empty() && model.type == problem_model.type)
    return cost.angle_from == "visible" ? AngleSource::kVisible : AngleSource::kState;
  return model.type == "rnn" ? AngleSource::kVisible : AngleSource::kState;
}


ProblemConfig ParseProblemConfig(const std::string& yaml_text, const std::string& source,
                                 const std::vector<Override>& overrides) {
  IssueLog log(source);
  const YAML::Node document = ParseDocument(
      yaml_text, source, overrides, log,
      "the file is empty; expected a mapping with model, horizon, cost, ... (see README 'Config reference')");
  ProblemConfig config;
  config.source = source;
  MapReader root(log, document, "");
  bool sized = false, delay_known = false;
  MapReader model = root.Map("model");
  if (!root.Has("model"))
    log.Add(document, "model", "missing required key (expected a mapping with type: cstr | linear | rnn | pendulum)");
  ReadModel(model, config, sized, delay_known);
  model.Finish();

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
    log.Add(document, "cost", "missing required key (expected state_weight, control_weight, terminal_weight)");
  else
    ReadCost(cost, config, sized);
  cost.Finish();
  MapReader solver = root.Map("solver");
  ReadSolver(solver, config.solver);
  ReadInitialControls(root, config, sized);
  if (root.Has("simulation")) {
    MapReader simulation = root.Map("simulation");
    ReadSimulation(simulation, config, sized);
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
    log.Add(output.Get("directory"), "output.directory", "expected a directory path, found an empty string");
  if (auto format = output.Choice("format", {"json", "csv", "both"}, false))
    config.output.format = *format;
  if (auto timings = output.Choice("timings", {"true", "false"}, false)) config.output.timings = *timings == "true";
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
  if (!config.model.weights_path.empty()) files.emplace_back("weights file", config.model.weights_path);
  if (config.simulation.has_plant && !config.simulation.plant_model.weights_path.empty())
    files.emplace_back("plant weights file", config.simulation.plant_model.weights_path);
  return files;
}

ProblemConfig LoadProblemConfig(const std::string& path, const std::vector<Override>& overrides) {
  return ParseProblemConfig(ReadConfigText(path), path, overrides);
}

namespace {
nlohmann::json ToJson(const Matrix& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    rows.push_back(row);
  }
  return rows;
}
nlohmann::json ToJson(const Vector& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

nlohmann::json ToJson(const ModelConfig& m) {
  nlohmann::json model = {{"type", m.type}, {"dt", m.dt}, {"delay", m.delay}, {"delay_steps", m.delay_steps}};
  if (m.type == "linear") {
    nlohmann::json lags = nlohmann::json::array();
    for (const auto& a : m.lag_matrices) lags.push_back(ToJson(a));
    model["A"] = lags;
    model["B"] = ToJson(m.input_matrix);
    model["c"] = ToJson(m.offset);
  }
  if (m.type == "rnn") {
    model["weights"] = m.weights_path;
    model["state_dim"] = m.state_dim;
    model["visible_dim"] = m.rnn_weights.visible_dim;
    model["control_dim"] = m.control_dim;
    model["observation"] = {{"kind", m.observation_kind}};
    if (m.observation_kind == "pendulum") model["observation"]["scale"] = m.pendulum.observation_scale;
  }
  if (m.type == "pendulum") {
    const PendulumParameters& p = m.pendulum;
    model["mass"] = p.mass;
    model["length"] = p.length;
    model["damping"] = p.damping;
    model["gravity"] = p.gravity;
    model["substeps"] = p.substeps;
    model["observation_scale"] = p.observation_scale;
  }
  return model;
}

nlohmann::json CostJson(const ProblemConfig& config) {
  const CostConfig& c = config.cost;
  if (c.type == CostConfig::Type::kPendulumAngle)
    return {{"type", "pendulum_angle"},
            {"angle_weight", c.angle_weight},
            {"control_weight", c.angle_control_weight},
            {"terminal_weight", c.angle_terminal_weight},
            {"target_angle", c.target_angle},
            {"angle_from", ResolveAngleSource(c, config.model, config.model) == AngleSource::kVisible
                               ? "visible"
                               : "state"}};
  // The quadratic cost keeps the form result.json has always had (no "type" key).
  return {{"state_weight", ToJson(c.state_weight)},
          {"control_weight", ToJson(c.control_weight)},
          {"terminal_weight", ToJson(c.terminal_weight)},
          {"target", ToJson(c.target)},
          {"window", c.window == CostWindow::kHistory ? "history" : "current"}};
}

nlohmann::json HistoryJson(const Matrix& history) {  // newest first, as in the config
  nlohmann::json rows = nlohmann::json::array();
  for (Eigen::Index j = 0; j < history.cols(); ++j) rows.push_back(ToJson(Vector(history.col(j))));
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

nlohmann::json ToJson(const ProblemConfig& c) {
  using nlohmann::json;
  const json model = ToJson(c.model);
  const json history = HistoryJson(c.initial_history);
  const auto& s = c.solver;
  json line_search = {{"type", ToString(s.line_search.type)}};
  if (s.line_search.type == LineSearchType::kFixed) {
    line_search["alpha"] = s.line_search.alpha;
  } else {
    line_search["alphas"] = s.line_search.alphas;
    line_search["min_reduction_ratio"] = s.line_search.min_reduction_ratio;
  }
  json initial_controls;
  switch (c.initial_controls.kind) {
    case InitialControlsConfig::Kind::kZeros: initial_controls = "zeros"; break;
    case InitialControlsConfig::Kind::kConstant: initial_controls = ToJson(c.initial_controls.constant); break;
    case InitialControlsConfig::Kind::kFile: initial_controls = {{"file", c.initial_controls.file}}; break;
  }
  json result = {
      {"model", model},
      {"initial_history", history},
      {"horizon", c.horizon},
      {"cost", CostJson(c)},
      {"solver",
       {{"method", ToString(s.method)},
        {"backend", ToString(s.backend)},
        {"max_iterations", s.max_iterations},
        {"cost_tolerance", s.cost_tolerance},
        {"step_tolerance", s.step_tolerance},
        {"line_search", line_search},
        {"regularization",
         {{"type", ToString(s.regularization.type)},
          {"initial", s.regularization.initial},
          {"factor", s.regularization.factor},
          {"min", s.regularization.min},
          {"max", s.regularization.max}}}}},
      {"initial_controls", initial_controls},
      {"output", {{"directory", c.output.directory}, {"format", c.output.format}, {"timings", c.output.timings}}},
  };
  if (c.simulation.present) {
    const auto& s = c.simulation;
    json simulation = {{"samples", s.samples}, {"seed", s.seed}, {"noise", s.noise},
                       {"feedback", ToJson(s.feedback)}, {"divergence_bound", s.divergence_bound},
                       {"threads", s.threads}};
    if (s.has_plant)
      simulation["plant"] = {{"model", ToJson(s.plant_model)}, {"initial_history", HistoryJson(s.plant_history)}};
    result["simulation"] = simulation;
  }
  return result;
}

}  // namespace ddpd::io
