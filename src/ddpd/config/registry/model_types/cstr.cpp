// SPDX-License-Identifier: BSD-3-Clause
// model.type cstr: the paper's two-stage reactor (models/cstr.hpp), n = 4, m = 2, explicit
// Euler with step dt and state delay tau = delay: k = delay / dt when that is a whole number of
// steps, else x(t - tau) is interpolated between window slots (delay_interpolation) and k is
// the oldest slot read.

#include "ddpd/models/cstr.hpp"

#include "ddpd/config/registry/model_registry.hpp"
#include "ddpd/models/euler_discretization.hpp"

namespace ddpd::io {
namespace {

constexpr int kMaxDelaySteps = 1'000'000;

class CstrSpec final : public ModelSpec {
 public:
  explicit CstrSpec(DelayInterpolation interpolation) : interpolation_(interpolation) {}

  std::shared_ptr<const DelayedDynamics> BuildDynamics(const ModelConfig& m) const override {
    // A whole delay is today's k-step model exactly (same bytes as before fractional delays).
    if (!HasFractionalDelay(m))
      return std::make_shared<EulerDiscretization>(std::make_shared<TwoStageCstr>(), m.dt,
                                                   m.delay_steps);
    return std::make_shared<EulerDiscretization>(std::make_shared<TwoStageCstr>(), m.dt,
                                                 m.delay / m.dt, interpolation_);
  }
  // Only a fractional delay is interpolated: a whole one reads its slot whatever the key says,
  // so its resolved section (and every output of it) stays as it was without the key.
  void AddJson(const ModelConfig& m, nlohmann::json& out) const override {
    if (HasFractionalDelay(m))
      out["delay_interpolation"] = NameOf(kDelayInterpolationNames, interpolation_);
  }

 private:
  DelayInterpolation interpolation_;
};

ModelSizesKnown Read(MapReader& section, ModelConfig& m) {
  m.state_dim = 4;
  m.control_dim = 2;
  const DelayInterpolation interpolation =
      section.Choice("delay_interpolation", kDelayInterpolationNames, false)
          .value_or(DelayInterpolation::kLinear);
  m.spec = std::make_shared<CstrSpec>(interpolation);
  ModelSizesKnown known{true, false};
  const bool dt_usable = ReadTimeStep(section, m, /*required=*/true, 0.0);
  const auto delay = section.Number("delay", true);
  if (delay && dt_usable)
    known.delay = ReadDelaySteps(section, m, *delay, kMaxDelaySteps, interpolation);
  else if (delay && *delay < 0)
    section.log().Add(section.Get("delay"), section.PathOf("delay"),
                      "expected a delay >= 0 (seconds), found " + DescribeNumber(*delay));
  return known;
}

}  // namespace

const ModelTypeEntry& CstrModelType() {
  static const ModelTypeEntry entry{"cstr", {"dt", "delay", "delay_interpolation"}, false, &Read};
  return entry;
}

}  // namespace ddpd::io
