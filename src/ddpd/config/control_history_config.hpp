// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// initial_control_history: the controls before t = 0 that a model with dead time reads
// (lag(u, l) or delay(u, seconds) of a control). A model carries the past controls it reads in
// its window, as states after its own (ControlHistory in model/delayed_dynamics.hpp); this fills
// those rows of the initial window.
//   initial_control_history: zeros           (the default)
//   initial_control_history: [m numbers]     the same controls at every past step
//   initial_control_history: {file: p.csv}   one row per past step, newest first (the first
//                                            row is u at t = -dt), columns named as the
//                                            controls (as initial_controls.file)
// A model that reads no past control ignores it.

#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "ddpd/config/registry/model_registry.hpp"
#include "ddpd/config/yaml_reader.hpp"
#include "ddpd/core/window.hpp"
#include "ddpd/model/delayed_dynamics.hpp"

namespace ddpd::io {

struct ControlHistoryConfig {
  enum class Kind { kZeros, kConstant, kFile } kind = Kind::kZeros;
  Vector constant;     // m
  std::string file;    // as given (relative to the working directory)
  Matrix past;         // kFile: m x R, column r = u_{-1-r}
  std::string origin;  // "file:line:column" of the key, for later messages
};

// The longest lag (steps) at which the model reads a past control; 0 when it reads none.
int LongestControlLag(const ModelConfig& model);

// Reads root's initial_control_history for model (sizes known when `sized`), the file too
// (its rows must cover the longest lag). Logs issues on root.log().
void ReadControlHistory(MapReader& root, const ModelConfig& model, bool sized,
                        ControlHistoryConfig& out);

// The resolved form: "zeros", a list, or {file: map(path)}.
nlohmann::json ToJson(const ControlHistoryConfig& config,
                      const std::function<std::string(const std::string&)>& map);

// history (n_x x (k+1), the model's own states) with the carried past controls' rows appended
// from config: the window the solver starts from. Unchanged when the model carries none.
// Throws ConfigError if the file cannot be read or its rows do not cover the longest lag.
// control_names: the model's (empty: u1..um), the file's column names.
Matrix WithControlHistory(const Matrix& history, const DelayedDynamics& dynamics,
                          const ControlHistoryConfig& config,
                          const std::vector<std::string>& control_names);

}  // namespace ddpd::io
