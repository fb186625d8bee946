// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/config/registry/model_types/rnn.hpp"

#include <cmath>
#include <optional>

#include "ddpd/config/observation_config.hpp"
#include "ddpd/core/delay_steps.hpp"
#include "ddpd/expr/expression_error.hpp"
#include "ddpd/formats/rnn_weights_file.hpp"
#include "ddpd/models/delayed_rnn.hpp"
#include "ddpd/plants/pendulum_observation.hpp"

namespace ddpd::io {

std::shared_ptr<const DelayedDynamics> RnnModelSpec::BuildDynamics(const ModelConfig&) const {
  return std::make_shared<DelayedRnnDynamics>(weights);
}

void RnnModelSpec::AddJson(const ModelConfig&, nlohmann::json& model) const {
  model["weights"] = weights_path;
}

void RnnModelSpec::AddDerivedJson(const ModelConfig&, nlohmann::json& derived) const {
  derived["visible_dim"] = weights.visible_dim;
  derived["observation"] = {{"kind", observation_kind}};
  if (observation_kind == "pendulum") derived["observation"]["scale"] = observation_scale;
  if (plant) derived["observation"]["plant"] = ToJson(*plant);
}

void RnnModelSpec::MapInputPaths(nlohmann::json& model, const PathMap& map) const {
  model["weights"] = map(weights_path);
}

std::string RnnModelSpec::RestHistory(const ModelConfig&, Matrix& history) const {
  if (!observation)
    return "the network in " + weights_path +
           " has no observation of a plant (observation.kind is '" + observation_kind +
           "'), so it has no at-rest window; give initial_state (n numbers) or initial_history";
  history = RnnRestHistory(weights, observation->RestValue());
  return "";
}

std::string RnnModelSpec::AngleSourceIssue(const ModelConfig& model, AngleSource source) const {
  if (source == AngleSource::kVisible && weights.visible_dim < 2)
    return "the angle from the visible coordinates needs visible_dim >= 2, the network in " +
           weights_path + " has " + std::to_string(weights.visible_dim);
  if (const std::string why = StateCountAngleSourceIssue(model, source); !why.empty()) return why;
  if (source == AngleSource::kState && observation_kind == "pendulum")
    return "the network's states are the pendulum observation scale (sin theta, -cos theta), not "
           "theta: use "
           "angle_from: visible";
  return "";
}

namespace {

// The plant and the observation the file records (the plant is read back through the
// registry); "" or what is wrong, naming the file's key.
std::string ReadRecordedObservation(const RnnWeightsFile& file, RnnModelSpec& spec) {
  const nlohmann::json& extra = file.observation_extra;
  if (extra.contains("plant") && file.observation_kind != "none") {
    IssueLog log(spec.weights_path);
    auto plant = std::make_shared<ModelConfig>();
    ReadRecordedModel(extra.at("plant"), *plant, log, "observation.plant");
    if (!log.empty()) return log.issues().front().key + ": " + log.issues().front().message;
    spec.plant = plant;
  }
  if (file.observation_kind == "pendulum") {
    spec.observation = std::make_shared<PendulumPositionObservation>(file.observation_scale);
  } else if (file.observation_kind != "none") {
    if (!spec.plant)
      return "observation.plant: missing (the " + file.observation_kind +
             " observation needs its plant)";
    ObservationChoice choice{file.observation_kind, {}};
    if (extra.contains("expressions"))
      choice.expressions = extra.at("expressions").get<std::vector<std::string>>();
    try {
      spec.observation = BuildObservation(*spec.plant, choice);
    } catch (const expr::ExpressionError& e) {
      return "observation.expressions: " + e.issues().front().ToString();
    } catch (const std::invalid_argument& e) {
      return std::string("observation.kind: ") + e.what();
    }
  }
  if (spec.observation && spec.observation->dim() != file.weights.visible_dim)
    return "visible_dim: the " + file.observation_kind + " observation has " +
           std::to_string(spec.observation->dim()) +
           " coordinates, found visible_dim = " + std::to_string(file.weights.visible_dim);
  return "";
}

// The config may set dt (default: the file's, else 0.02 s) and may repeat the delay, which must
// then be k dt.
ModelSizesKnown Read(MapReader& section, ModelConfig& m) {
  constexpr double kDefaultDt = 0.02;  // the paper authors' sampling interval
  bool loaded = false;
  RnnWeightsFile file;
  auto spec = std::make_shared<RnnModelSpec>();
  std::optional<WeightsFileNesting> nesting;  // held while the file's recorded plant is read
  if (const auto path = section.String("weights", true)) {
    spec->weights_path = *path;
    nesting.emplace(*path);
    if (!nesting->error().empty())
      section.log().Add(section.Get("weights"), section.PathOf("weights"), nesting->error());
    else
      try {
        file = LoadRnnWeightsFile(*path);
        loaded = true;
      } catch (const ConfigError& e) {
        for (const ConfigIssue& issue : e.issues())
          section.log().Add(section.Get("weights"), section.PathOf("weights"),
                            "cannot use the weights file " + issue.location + ": " +
                                (issue.key.empty() ? "" : issue.key + ": ") + issue.message);
      }
  }
  const bool dt_usable =
      ReadTimeStep(section, m, /*required=*/false, loaded && file.dt > 0 ? file.dt : kDefaultDt);
  const auto delay = section.Number("delay", false);
  if (!loaded) return {};
  spec->weights = file.weights;
  spec->observation_kind = file.observation_kind;
  spec->observation_scale = file.observation_scale;
  if (const std::string why = ReadRecordedObservation(file, *spec); !why.empty()) {
    section.log().Add(section.Get("weights"), section.PathOf("weights"),
                      "cannot use the weights file " + spec->weights_path + ": " + why);
    return {};
  }
  m.state_dim = file.weights.state_dim;
  m.control_dim = file.weights.control_dim;
  m.delay_steps = file.weights.delay_steps;
  m.delay = m.delay_steps * m.dt;
  m.spec = spec;
  if (delay && dt_usable && WholeDelaySteps(*delay / m.dt) != m.delay_steps)
    section.log().Add(section.Get("delay"), section.PathOf("delay"),
                      "the network in " + spec->weights_path +
                          " has k = " + std::to_string(m.delay_steps) +
                          " delay steps, so delay must be k dt = " + DescribeNumber(m.delay) +
                          " s (or be left out; a network's delay is its lag blocks, whole steps "
                          "only, never between them), found " +
                          DescribeNumber(*delay));
  return {true, true};
}

}  // namespace

const ModelTypeEntry& RnnModelType() {
  static const ModelTypeEntry entry{"rnn", {"weights", "dt", "delay"}, true, &Read};
  return entry;
}

}  // namespace ddpd::io
