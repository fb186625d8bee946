// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/config/registry/cost_registry.hpp"

namespace ddpd::io {

const std::vector<const CostTypeEntry*>& CostTypes() {
#define DDPD_LIST_COST_TYPE(Name) &Name##CostType(),
  static const std::vector<const CostTypeEntry*> types = {DDPD_COST_TYPES(DDPD_LIST_COST_TYPE)};
#undef DDPD_LIST_COST_TYPE
  return types;
}

void ReadCostSection(MapReader& section, const ModelConfig& model, bool sized, CostConfig& cost) {
  const CostTypeEntry* entry = CostTypes().front();
  if (section.Has("type")) {
    std::vector<std::string> names;
    for (const CostTypeEntry* candidate : CostTypes()) names.push_back(candidate->name);
    const auto type = section.Choice("type", names, false);
    entry = nullptr;
    for (const CostTypeEntry* candidate : CostTypes())
      if (type && *type == candidate->name) entry = candidate;
    if (!entry) {
      for (const CostTypeEntry* candidate : CostTypes())
        for (const std::string& key : candidate->keys) section.Get(key);
      return;
    }
  }
  cost.type = entry->name;
  cost.spec = entry->read(section, model, sized);
}

}  // namespace ddpd::io
