// SPDX-License-Identifier: BSD-3-Clause
// libFuzzer target: the weights file of an `rnn` model (formats/rnn_weights_file.hpp) from its
// text. A file that loads must be a network the model accepts, and must save and load back to the
// same weights bit for bit (the documented round trip).

#include <cstddef>
#include <cstdint>
#include <string>

#include "ddpd/formats/rnn_weights_file.hpp"
#include "ddpd/models/delayed_rnn.hpp"
#include "fuzz_common.hpp"

using namespace ddpd;

namespace {
bool SameWeights(const RnnWeights& a, const RnnWeights& b) {
  if (a.delay_steps != b.delay_steps || a.state_dim != b.state_dim ||
      a.visible_dim != b.visible_dim || a.control_dim != b.control_dim ||
      a.lag_weights.size() != b.lag_weights.size())
    return false;
  for (size_t j = 0; j < a.lag_weights.size(); ++j)
    if (a.lag_weights[j] != b.lag_weights[j] || a.lag_biases[j] != b.lag_biases[j]) return false;
  return a.input_weight == b.input_weight && a.input_bias == b.input_bias;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  io::RnnWeightsFile file;
  if (!fuzz::CleanErrorOr([&] { file = io::ParseRnnWeightsText(text, "fuzz.json"); })) return 0;
  fuzz::Check(file.weights.Validate().empty(),
              "loaded weights are invalid: " + file.weights.Validate());
  const DelayedRnnDynamics dynamics(file.weights);  // as BuildProblem makes the model
  fuzz::Check(dynamics.state_dim() == file.weights.state_dim, "model size differs from the file's");
  // Saving a loaded file must work, and reading it back must give the same numbers.
  const std::string saved = io::RnnWeightsToJson(file).dump();
  io::RnnWeightsFile again;
  if (!fuzz::CleanErrorOr([&] { again = io::ParseRnnWeightsText(saved, "fuzz-saved.json"); }))
    fuzz::Finding("a loaded weights file does not load again after saving");
  fuzz::Check(SameWeights(file.weights, again.weights), "save/load round trip changed the weights");
  fuzz::Check(file.observation_kind == again.observation_kind && file.dt == again.dt &&
                  (file.observation_kind != "pendulum" ||
                   file.observation_scale == again.observation_scale),
              "save/load round trip changed the observation or dt");
  return 0;
}
