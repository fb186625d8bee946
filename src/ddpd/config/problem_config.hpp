// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The YAML problem spec as plain structs, with every default filled in, and its reader.
// Key names are the users' contract (docs/config.md); keep them.

#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "ddpd/config/config_document.hpp"
#include "ddpd/config/config_error.hpp"
#include "ddpd/config/constraint_expressions.hpp"
#include "ddpd/config/control_history_config.hpp"
#include "ddpd/config/registry/cost_registry.hpp"
#include "ddpd/config/registry/model_registry.hpp"
#include "ddpd/core/window.hpp"
#include "ddpd/model/control_bounds.hpp"
#include "ddpd/sim/closed_loop_policy.hpp"
#include "ddpd/sim/monte_carlo.hpp"
#include "ddpd/sim/receding_horizon.hpp"
#include "ddpd/solver/options.hpp"

namespace ddpd::io {

struct InitialControlsConfig {
  enum class Kind { kZeros, kConstant, kFile } kind = Kind::kZeros;
  Vector constant;
  std::string file;
};

struct OutputConfig {
  std::string directory;        // default: out/<config file stem>
  std::string format = "both";  // json | csv | both
  // false: every wall-clock field is written as null (JSON) or an empty cell (CSV), so that the
  // same config gives byte-identical files (--no-timings).
  bool timings = true;
};

// The simulation: section (ddpd simulate). The plant defaults to the problem's own model and
// initial history; the sample cost is the problem's cost over the plant's window.
struct SimulationConfig {
  bool present = false;
  // samples, seed, noise (sigma: each step adds N(0, sigma^2 dt) to every state),
  // divergence_bound and threads (0: all cores) as SimulatePolicy takes them. Its saturation
  // stays empty here: ddpd simulate sets it from constraints.control when saturate is true.
  SimulationOptions monte_carlo;
  FeedbackSelection feedback;
  bool saturate = true;  // clamp the closed-loop control to constraints.control (when given)
  // observer: network or kalman. A policy solved on a network, on a plant seen through its
  // observation: the gains of every network state act on (observer - nominal)
  // (sim/network_observer.hpp); observer_settings say how the observer corrects its estimate.
  bool network_observer = false;
  NetworkObserverSettings observer_settings;
  bool has_plant = false;
  ModelConfig plant_model;
  Matrix plant_history;  // n x (k_plant + 1), newest first
};

// A closed-loop spread of 20 samples unless the mpc: section says otherwise (the library's
// default is a single run).
inline constexpr int kDefaultMpcSamples = 20;
inline RecedingHorizonOptions DefaultMpcOptions() {
  RecedingHorizonOptions options;
  options.samples = kDefaultMpcSamples;
  return options;
}

// The mpc: section (ddpd mpc): receding-horizon control of a plant (default the problem's own
// model) by re-solving the problem from the plant's measured window (sim/receding_horizon.hpp).
struct MpcConfig {
  bool present = false;
  // As RunRecedingHorizon takes them. steps and horizon default to the config's horizon (set
  // by the reader, or by ddpd mpc when there is no mpc: section); samples to kDefaultMpcSamples.
  RecedingHorizonOptions receding_horizon = DefaultMpcOptions();
  // A network model on an observed plant re-solves from the observer's window: observer
  // network (kReplace, the default) or kalman (kKalman). observer_given: the key was written.
  NetworkObserverSettings observer_settings;
  bool observer_given = false;
  bool has_plant = false;
  ModelConfig plant_model;
  Matrix plant_history;
};

struct ProblemConfig {
  std::string source;  // the config file path
  // "file:line:column" (or the --set option) of every key path the reader found, e.g.
  // "simulation.feedback.blocks", for checks made after parsing (config/yaml_reader.hpp).
  std::map<std::string, std::string> locations;
  // The location of key, else of its nearest enclosing key that is in the file, else source.
  std::string Where(const std::string& key) const;
  ModelConfig model;
  // n x (k+1), newest first. `initial_state: at_rest` (and, for a model whose spec says so,
  // leaving both initial_state and initial_history out) is the model's rest window
  // (HasRestWindow::RestHistory).
  Matrix initial_history;
  bool constant_history = true;
  int horizon = 0;
  CostConfig cost;
  SolverOptions solver;
  InitialControlsConfig initial_controls;
  ControlHistoryConfig initial_control_history;  // u before t = 0, for a model with dead time
  ControlBounds control_bounds;                  // constraints.control; empty: unconstrained
  // constraints.path, terminal and rate: compiled on the model by BuildProblem (every one was
  // compiled when the config was read, so that compiling them again cannot fail).
  PathConstraintsConfig constraints;
  OutputConfig output;
  SimulationConfig simulation;
  MpcConfig mpc;
  double memory_limit = 0;  // limits.memory in bytes; 0: the default budget (memory_estimate.hpp)
};

// Reads, applies overrides and validates. Throws ConfigError listing every issue found.
ProblemConfig LoadProblemConfig(const std::string& path,
                                const std::vector<Override>& overrides = {});
// Same, from YAML text (source names it in messages).
ProblemConfig ParseProblemConfig(const std::string& yaml_text, const std::string& source,
                                 const std::vector<Override>& overrides = {});

// The files a run of this config reads, as (kind, path): the config itself, the initial
// controls file, the weights files of the model and of the simulation and mpc plants, and of
// the plants those networks record (ModelInputFiles). An output must spare them.
std::vector<std::pair<std::string, std::string>> InputFiles(const ProblemConfig& config);

// The fully resolved config (every default filled in), as written into result.json: a config
// that reads back as this one (derived values such as k and n are not in it: ProblemJson).
// written_to: the directory of the file that will hold it. Given, every relative input path
// (weights files, initial_controls.file) is written relative to that directory and the config
// says `paths_relative_to: config_file`, so that it still finds its inputs when it is read from
// there, from any working directory; empty, the paths are written relative to the working
// directory (`paths_relative_to: working_directory`).
nlohmann::json ToJson(const ProblemConfig& config, const std::string& written_to = "");
// What result.json records about the problem besides the config: ModelDerivedJson of its model
// (delay, delay_steps, state_dim, control_dim; a network's visible_dim and observation).
nlohmann::json ProblemJson(const ProblemConfig& config);

// path (relative to the working directory, or absolute) as a file in directory records it:
// relative to directory, unless the two have no directory in common but the root (then
// absolute). Symbolic links are resolved in both.
std::string RecordedInputPath(const std::string& path, const std::string& directory);
nlohmann::json ToJson(const FeedbackSelection& feedback);

// The observer as the resolved config writes it: "network", or {type: kalman, its variances}.
nlohmann::json ObserverJson(const NetworkObserverSettings& settings);

}  // namespace ddpd::io
