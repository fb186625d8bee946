// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The constraints: section: box limits on the controls,
//   constraints: {control: {lower: L, upper: U}}
// each a scalar (every control) or m numbers; -.inf / .inf allowed, NaN not; lower <= upper
// elementwise. Absent: unconstrained (empty bounds). Its path, terminal and rate keys are
// expressions (constraint_expressions.hpp).

#include <nlohmann/json.hpp>

#include "ddpd/config/constraint_expressions.hpp"
#include "ddpd/config/yaml_reader.hpp"
#include "ddpd/model/control_bounds.hpp"

namespace ddpd::io {

// root: the problem's root mapping; model: the problem's (sized: its sizes are known).
void ReadConstraints(MapReader& root, const ModelConfig& model, bool sized, ControlBounds& bounds,
                     PathConstraintsConfig& expressions);

// {"control": {"lower": [...], "upper": [...]}} with an infinite bound as the string "-.inf" or
// ".inf" (JSON has no infinity; YAML reads those strings back as the numbers).
nlohmann::json ToJson(const ControlBounds& bounds);

}  // namespace ddpd::io
