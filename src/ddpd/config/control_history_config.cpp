// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/config/control_history_config.hpp"

#include <algorithm>
#include <stdexcept>

#include "ddpd/config/config_error.hpp"
#include "ddpd/formats/controls_csv.hpp"

namespace ddpd::io {

namespace {

// m x rows, column r = u_{-1-r}: the file's first rows (newest first).
Matrix ReadHistoryFile(const ControlHistoryConfig& config, std::vector<std::string> names,
                       int control_dim, int rows) {
  for (int c = static_cast<int>(names.size()); c < control_dim; ++c)
    names.push_back("u" + std::to_string(c + 1));
  ControlsCsvUse use;
  use.key = "initial_control_history.file";
  use.kind = "initial control history file";
  use.rows_reason = "one per past step, newest first: the longest dead time is " +
                    std::to_string(rows) + " steps";
  return ReadControlsCsv(config.file, names, rows, config.origin, "", use);
}

}  // namespace

int LongestControlLag(const ModelConfig& model) {
  if (!model.spec) return 0;
  const std::shared_ptr<const DelayedDynamics> dynamics = model.spec->BuildDynamics(model);
  const ControlHistory* history = dynamics ? dynamics->control_history() : nullptr;
  if (!history || history->longest_lag.empty()) return 0;
  return *std::max_element(history->longest_lag.begin(), history->longest_lag.end());
}

void ReadControlHistory(MapReader& root, const ModelConfig& model, bool sized,
                        ControlHistoryConfig& out) {
  const std::string key = "initial_control_history";
  if (!root.Has(key)) return;
  const YAML::Node node = root.Get(key);
  out.origin = root.log().LocationOf(node, key);
  if (node.IsScalar()) {
    if (node.Scalar() == "zeros") return;
    root.log().Add(node, key,
                   "expected 'zeros', a list of m numbers (the controls at every step before t = "
                   "0) or {file: path.csv}, found " +
                       Describe(node));
  } else if (node.IsSequence()) {
    out.kind = ControlHistoryConfig::Kind::kConstant;
    if (!sized) return;
    if (auto constant = ReadVector(root.log(), node, key, model.control_dim))
      out.constant = *constant;
  } else {
    MapReader file(root.log(), node, key);
    if (auto path = file.String("file", true)) {
      out.kind = ControlHistoryConfig::Kind::kFile;
      out.file = *path;
      if (out.file.empty())
        root.log().Add(file.Get("file"), key + ".file",
                       "expected a file path, found an empty string");
    }
    file.Finish();
  }
  // Read now, so that a bad file is a config error of every command (exit 2, nothing
  // written); the problem builder reuses the rows.
  const int longest = sized ? LongestControlLag(model) : 0;
  if (out.kind == ControlHistoryConfig::Kind::kFile && !out.file.empty() && longest > 0) {
    try {
      out.past = ReadHistoryFile(out, model.spec->ControlNames(model), model.control_dim, longest);
    } catch (const ConfigError& error) {
      for (const ConfigIssue& issue : error.issues()) root.log().AddIssue(issue);
    }
  }
}

nlohmann::json ToJson(const ControlHistoryConfig& c,
                      const std::function<std::string(const std::string&)>& map) {
  switch (c.kind) {
    case ControlHistoryConfig::Kind::kZeros:
      return "zeros";
    case ControlHistoryConfig::Kind::kConstant:
      return std::vector<double>(c.constant.data(), c.constant.data() + c.constant.size());
    case ControlHistoryConfig::Kind::kFile:
      return {{"file", map ? map(c.file) : c.file}};
  }
  return "zeros";
}

Matrix WithControlHistory(const Matrix& history, const DelayedDynamics& dynamics,
                          const ControlHistoryConfig& config,
                          const std::vector<std::string>& control_names) {
  const ControlHistory* carried = dynamics.control_history();
  if (!carried || carried->controls.empty()) return history;
  const int n_x = carried->model_states, blocks = static_cast<int>(history.cols());
  const int carried_count = static_cast<int>(carried->controls.size());
  const int longest = *std::max_element(carried->longest_lag.begin(), carried->longest_lag.end());
  // column r = u_{-1-r}: what the window's block r holds in the carried rows.
  Matrix past = Matrix::Zero(dynamics.control_dim(), std::max(longest, 1));
  switch (config.kind) {
    case ControlHistoryConfig::Kind::kZeros:
      break;
    case ControlHistoryConfig::Kind::kConstant:
      past = config.constant.replicate(1, past.cols());
      break;
    case ControlHistoryConfig::Kind::kFile:
      past = config.past.cols() >= longest
                 ? config.past
                 : ReadHistoryFile(config, control_names, dynamics.control_dim(), longest);
      break;
  }
  Matrix window(n_x + carried_count, blocks);
  window.topRows(n_x) = history;
  // Blocks at or beyond a control's longest lag are never read; they repeat the oldest value
  // given, so the window holds no made-up number.
  for (int h = 0; h < carried_count; ++h)
    for (int j = 0; j < blocks; ++j)
      window(n_x + h, j) = past(carried->controls[h], std::min<int>(j, past.cols() - 1));
  return window;
}

}  // namespace ddpd::io
