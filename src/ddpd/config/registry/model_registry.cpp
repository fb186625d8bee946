// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/config/registry/model_registry.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "ddpd/core/delay_steps.hpp"

namespace ddpd::io {

nlohmann::json MatrixJson(const Matrix& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    rows.push_back(row);
  }
  return rows;
}

const std::vector<const ModelTypeEntry*>& ModelTypes() {
#define DDPD_LIST_MODEL_TYPE(Name) &Name##ModelType(),
  static const std::vector<const ModelTypeEntry*> types = {DDPD_MODEL_TYPES(DDPD_LIST_MODEL_TYPE)};
#undef DDPD_LIST_MODEL_TYPE
  return types;
}

std::vector<std::string> ModelTypeNames() {
  std::vector<std::string> names;
  for (const ModelTypeEntry* entry : ModelTypes()) names.push_back(entry->name);
  return names;
}

std::string ModelTypeList(const char* separator) {
  std::string list;
  for (const ModelTypeEntry* entry : ModelTypes())
    list += (list.empty() ? "" : separator) + std::string(entry->name);
  return list;
}

ModelSizesKnown ReadModelSection(MapReader& section, ModelConfig& model) {
  const auto type = section.Choice("type", ModelTypeNames(), true);
  const ModelTypeEntry* entry = nullptr;
  for (const ModelTypeEntry* candidate : ModelTypes())
    if (type && *type == candidate->name) entry = candidate;
  if (!entry) {
    for (const ModelTypeEntry* candidate : ModelTypes())
      for (const std::string& key : candidate->keys) section.Get(key);
    return {};
  }
  model.type = entry->name;
  return entry->read(section, model);
}

nlohmann::json ToJson(const ModelConfig& m, const PathMap& map) {
  nlohmann::json model = {{"type", m.type}, {"dt", m.dt}};
  const ModelTypeEntry* entry = nullptr;
  for (const ModelTypeEntry* candidate : ModelTypes())
    if (m.type == candidate->name) entry = candidate;
  if (entry && std::find(entry->keys.begin(), entry->keys.end(), "delay") != entry->keys.end())
    model["delay"] = m.delay;
  if (m.spec) m.spec->AddJson(m, model);
  if (m.spec && map) m.spec->MapInputPaths(model, map);
  return model;
}

nlohmann::json ModelDerivedJson(const ModelConfig& m) {
  nlohmann::json derived = {{"delay", m.delay},
                            {"delay_steps", m.delay_steps},
                            {"state_dim", m.state_dim},
                            {"control_dim", m.control_dim}};
  if (m.spec) m.spec->AddDerivedJson(m, derived);
  return derived;
}

std::vector<std::pair<std::string, std::string>> ModelInputFiles(const ModelConfig& model,
                                                                 const std::string& kind) {
  std::vector<std::pair<std::string, std::string>> files;
  std::string recorded_by;
  for (const ModelConfig* m = &model; m && m->spec && files.size() < 64;) {
    for (const std::string& file : m->spec->InputFiles())
      files.emplace_back(
          recorded_by.empty() ? kind : "weights file of the plant recorded in " + recorded_by,
          file);
    const auto* network = m->As<RecordedNetworkPlant>();
    const auto plant = network ? network->RecordedPlant() : nullptr;
    if (!plant) break;
    const auto own = m->spec->InputFiles();
    recorded_by = own.empty() ? std::string("a weights file") : own.front();
    m = plant.get();
  }
  return files;
}

std::shared_ptr<const DelayedDynamics> BuildDynamics(const ModelConfig& model) {
  if (!model.spec)
    throw std::logic_error("BuildDynamics: model section '" + model.type + "' was not read");
  return model.spec->BuildDynamics(model);
}

bool ReadTimeStep(MapReader& section, ModelConfig& model, bool required, double fallback) {
  const auto dt =
      required ? section.Number("dt", true) : std::optional<double>(section.Number("dt", fallback));
  if (!dt) return false;
  if (!(*dt > 0)) {
    section.log().Add(section.Get("dt"), section.PathOf("dt"),
                      "expected a number > 0, found " + DescribeNumber(*dt));
    return false;
  }
  model.dt = *dt;
  return true;
}

bool ReadDelaySteps(MapReader& section, ModelConfig& model, double delay, int max_steps,
                    std::optional<DelayInterpolation> fractional,
                    const std::string& whole_only_why) {
  if (delay < 0) {
    section.log().Add(section.Get("delay"), section.PathOf("delay"),
                      "expected a delay >= 0 (seconds), found " + DescribeNumber(delay));
    return false;
  }
  const double steps = delay / model.dt;
  const std::optional<double> whole = WholeDelaySteps(steps);
  // A fractional delay reads one or two slots beyond floor(steps): the window must hold them.
  const double window = whole || !fractional || !(steps <= max_steps)
                            ? steps
                            : FractionalDelayWindow(steps, *fractional);
  if (!(window <= max_steps)) {
    section.log().Add(section.Get("delay"), section.PathOf("delay"),
                      "expected k = delay / dt of at most " + std::to_string(max_steps) +
                          ", found " + DescribeNumber(delay) + " / " + DescribeNumber(model.dt) +
                          " = " + DescribeNumber(steps) +
                          (window == steps ? std::string()
                                           : " (a window of " + DescribeNumber(window) +
                                                 " steps, with the interpolation)") +
                          ", which exceeds the limit on k");
    return false;
  }
  if (!whole && !fractional) {
    section.log().Add(
        section.Get("delay"), section.PathOf("delay"),
        "expected a whole number of time steps: delay / dt = " + DescribeNumber(delay) + " / " +
            DescribeNumber(model.dt) + " = " + DescribeNumber(steps) + " is not an integer" +
            (whole_only_why.empty() ? std::string() : " (" + whole_only_why + ")"));
    return false;
  }
  model.delay = delay;
  model.delay_steps = static_cast<int>(whole ? *whole : window);
  return true;
}

bool HasFractionalDelay(const ModelConfig& model) {
  return !WholeDelaySteps(model.delay / model.dt).has_value();
}

ModelSizesKnown ReadUndelayedModel(MapReader& section, ModelConfig& model, const std::string& name,
                                   double dt, int state_dim, int control_dim,
                                   std::shared_ptr<const ModelSpec> spec) {
  if (const auto delay = section.Number("delay", false); delay && *delay != 0)
    section.log().Add(section.Get("delay"), section.PathOf("delay"),
                      name + " has no delay (k = 0): leave delay out or set it to 0, found " +
                          DescribeNumber(*delay));
  model.dt = dt;
  model.delay = 0;
  model.delay_steps = 0;
  model.state_dim = state_dim;
  model.control_dim = control_dim;
  model.spec = std::move(spec);
  return {true, true};
}

}  // namespace ddpd::io
