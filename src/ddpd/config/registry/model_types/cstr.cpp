// SPDX-License-Identifier: BSD-3-Clause
// model.type cstr: the paper's two-stage reactor (models/cstr.hpp), n = 4, m = 2, explicit
// Euler with step dt and state delay k = delay / dt.

#include "ddpd/models/cstr.hpp"

#include "ddpd/config/registry/model_registry.hpp"
#include "ddpd/models/euler_discretization.hpp"

namespace ddpd::io {
namespace {

constexpr int kMaxDelaySteps = 1'000'000;

class CstrSpec final : public ModelSpec {
 public:
  std::shared_ptr<const DelayedDynamics> BuildDynamics(const ModelConfig& m) const override {
    return std::make_shared<EulerDiscretization>(std::make_shared<TwoStageCstr>(), m.dt,
                                                 m.delay_steps);
  }
};

ModelSizesKnown Read(MapReader& section, ModelConfig& m) {
  m.state_dim = 4;
  m.control_dim = 2;
  m.spec = std::make_shared<CstrSpec>();
  ModelSizesKnown known{true, false};
  const bool dt_usable = ReadTimeStep(section, m, /*required=*/true, 0.0);
  const auto delay = section.Number("delay", true);
  if (delay && dt_usable)
    known.delay = ReadDelaySteps(section, m, *delay, kMaxDelaySteps);
  else if (delay && *delay < 0)
    section.log().Add(section.Get("delay"), section.PathOf("delay"),
                      "expected a delay >= 0 (seconds), found " + DescribeNumber(*delay));
  return known;
}

}  // namespace

const ModelTypeEntry& CstrModelType() {
  static const ModelTypeEntry entry{"cstr", {"dt", "delay"}, false, &Read};
  return entry;
}

}  // namespace ddpd::io
