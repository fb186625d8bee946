// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// model.type rnn: the paper's delayed recurrent network (models/delayed_rnn.hpp), loaded from a
// weights file (formats/rnn_weights_file.hpp) that gives k, n, m and the visible states' meaning.

#include "ddpd/config/registry/model_registry.hpp"
#include "ddpd/models/rnn_weights.hpp"

namespace ddpd::io {

class RnnModelSpec final : public ModelSpec,
                           public HasRestWindow,
                           public RecordedNetworkPlant,
                           public AngleSourceRules {
 public:
  std::string weights_path;
  RnnWeights weights;
  std::string observation_kind;              // the file's (formats/rnn_weights_file.hpp)
  double observation_scale = 0.9;            // pendulum: visible = scale (sin theta, -cos theta)
  std::shared_ptr<const ModelConfig> plant;  // the recorded plant, if the file has one
  std::shared_ptr<const Observation> observation;  // the visible states' map (null: none)

  std::shared_ptr<const DelayedDynamics> BuildDynamics(const ModelConfig& model) const override;
  void AddJson(const ModelConfig& model, nlohmann::json& json) const override;
  // visible_dim and the recorded observation (its kind, scale and plant).
  void AddDerivedJson(const ModelConfig& model, nlohmann::json& json) const override;
  void MapInputPaths(nlohmann::json& json, const PathMap& map) const override;
  // Every one of the k+1 blocks is [the observation at the plant's rest; hidden = 0], exactly
  // the window `ddpd train` starts every sequence from (RnnRestHistory).
  std::string RestHistory(const ModelConfig& model, Matrix& history) const override;
  bool RestIsDefaultHistory() const override { return true; }
  std::shared_ptr<const ModelConfig> RecordedPlant() const override { return plant; }
  std::shared_ptr<const Observation> VisibleObservation() const override { return observation; }
  std::vector<std::string> InputFiles() const override { return {weights_path}; }
  AngleSource DefaultAngleSource() const override { return AngleSource::kVisible; }
  std::string AngleSourceIssue(const ModelConfig& model, AngleSource source) const override;
};

}  // namespace ddpd::io
