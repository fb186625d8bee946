// SPDX-License-Identifier: BSD-3-Clause
// model.type linear: x_{i+1} = sum_j A_j x_{i-j} + B u_i + c (models/linear_delayed.hpp);
// k = len(A) - 1, dt only labels the t column.

#include "ddpd/config/registry/model_registry.hpp"
#include "ddpd/models/linear_delayed.hpp"

namespace ddpd::io {
namespace {

class LinearSpec final : public ModelSpec {
 public:
  std::vector<Matrix> lag_matrices;  // A_0..A_k
  Matrix input_matrix;               // B
  Vector offset;                     // c (zero if absent)

  std::shared_ptr<const DelayedDynamics> BuildDynamics(const ModelConfig&) const override {
    return std::make_shared<LinearDelayedDynamics>(lag_matrices, input_matrix, offset);
  }
  void AddJson(const ModelConfig&, nlohmann::json& model) const override {
    nlohmann::json lags = nlohmann::json::array();
    for (const auto& a : lag_matrices) lags.push_back(MatrixJson(a));
    model["A"] = lags;
    model["B"] = MatrixJson(input_matrix);
    model["c"] = std::vector<double>(offset.data(), offset.data() + offset.size());
  }
};

ModelSizesKnown Read(MapReader& section, ModelConfig& m) {
  auto spec = std::make_shared<LinearSpec>();
  ReadTimeStep(section, m, /*required=*/false, 1.0);
  // Its delay is structural (one lag matrix per step): a `delay` key is refused with that reason
  // rather than as a mere unknown key, since other types take one.
  if (section.Has("delay"))
    section.log().Add(section.Get("delay"), section.PathOf("delay"),
                      "a linear model has no delay key: its delay is k = len(A) - 1 whole steps, "
                      "one lag matrix A_j per step, never between steps (a delay in seconds or "
                      "between steps needs an ode model or cstr); remove the key, found " +
                          Describe(section.Get("delay")));
  const YAML::Node a = section.Get("A");
  if (!section.Has("A")) {
    section.log().Add(section.node(), section.PathOf("A"),
                      "missing required key (expected a list of n x n lag matrices A_0..A_k)");
  } else if (!a.IsSequence() || a.size() == 0 || !a[0].IsSequence() || a[0].size() == 0 ||
             !a[0][0].IsSequence()) {
    section.log().Add(a, section.PathOf("A"),
                      "expected a list of n x n matrices [A_0, A_1, ...], found " + Describe(a));
  } else {
    const int n = static_cast<int>(a[0].size());
    bool ok = true;
    for (size_t j = 0; j < a.size(); ++j) {
      auto lag = ReadMatrix(section.log(), a[j],
                            section.PathOf("A") + "[" + std::to_string(j) + "]", n, n);
      ok = ok && lag.has_value();
      if (lag) spec->lag_matrices.push_back(*lag);
    }
    if (ok) {
      m.state_dim = n;
      m.delay_steps = static_cast<int>(a.size()) - 1;
    }
  }
  if (!section.Has("B")) {
    section.log().Add(section.node(), section.PathOf("B"),
                      "missing required key (expected an n x m matrix)");
  } else if (m.state_dim > 0) {
    auto input = ReadMatrix(section.log(), section.Get("B"), section.PathOf("B"), m.state_dim, -1);
    if (input) {
      spec->input_matrix = *input;
      m.control_dim = static_cast<int>(input->cols());
    }
  }
  if (section.Has("c") && m.state_dim > 0) {
    auto offset = ReadVector(section.log(), section.Get("c"), section.PathOf("c"), m.state_dim);
    if (offset) spec->offset = *offset;
  }
  if (spec->offset.size() == 0 && m.state_dim > 0) spec->offset = Vector::Zero(m.state_dim);
  m.delay = m.delay_steps * m.dt;
  m.spec = spec;
  const bool sized = m.state_dim > 0 && m.control_dim > 0;
  return {sized, sized};
}

}  // namespace

const ModelTypeEntry& LinearModelType() {
  static const ModelTypeEntry entry{"linear", {"dt", "A", "B", "c"}, false, &Read};
  return entry;
}

}  // namespace ddpd::io
