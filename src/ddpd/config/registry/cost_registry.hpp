// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The cost registry: every `cost.type` is one entry in its own file under io/cost_types/,
// read, built and written back only through here (the same shape as
// config/registry/model_registry.hpp). Adding a cost type is one new file plus one line in
// DDPD_COST_TYPES below.

#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "ddpd/config/registry/model_registry.hpp"
#include "ddpd/model/window_cost.hpp"

namespace ddpd::io {

struct ProblemConfig;

// The resolved `cost:` section of one type.
class CostSpec {
 public:
  virtual ~CostSpec() = default;
  // The stage and terminal costs over `model`'s window: the problem's own model, or a plant
  // of `ddpd simulate` (problem_model is then the problem's, for choices made relative to it).
  virtual std::shared_ptr<const WindowCost> BuildStage(const ModelConfig& problem_model,
                                                       const ModelConfig& model) const = 0;
  virtual std::shared_ptr<const WindowCost> BuildTerminal(const ModelConfig& problem_model,
                                                          const ModelConfig& model) const = 0;
  // "" when the cost applies to a plant `model`, else why not (with the config's locations).
  virtual std::string PlantIssue(const ProblemConfig&, const ModelConfig&) const { return ""; }
  // The resolved section as written into result.json.
  virtual nlohmann::json ToJson(const ModelConfig& problem_model) const = 0;
};

struct CostConfig {
  std::string type = "quadratic";
  std::shared_ptr<const CostSpec> spec;  // null until the section was read without errors

  template <class Spec>
  const Spec* As() const {
    return dynamic_cast<const Spec*>(spec.get());
  }
};

struct CostTypeEntry {
  const char* name;
  std::vector<std::string> keys;  // the section's keys besides `type`
  // Reads the section for `model` (sized: its n and m are known) into a spec, logging issues.
  std::shared_ptr<const CostSpec> (*read)(MapReader& section, const ModelConfig& model, bool sized);
};

// The registry, in the order listed to users; the first is the default when `type` is absent.
#define DDPD_COST_TYPES(X) X(Quadratic) X(PendulumAngle) X(Expression)
#define DDPD_DECLARE_COST_TYPE(Name) const CostTypeEntry& Name##CostType();
DDPD_COST_TYPES(DDPD_DECLARE_COST_TYPE)
#undef DDPD_DECLARE_COST_TYPE

const std::vector<const CostTypeEntry*>& CostTypes();

// Reads a cost section for `model`. An unknown type marks every type's keys as known.
void ReadCostSection(MapReader& section, const ModelConfig& model, bool sized, CostConfig& cost);

}  // namespace ddpd::io
