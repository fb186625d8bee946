// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The constraints: section: box limits on the controls,
//   constraints: {control: {lower: L, upper: U}}
// each a scalar (every control) or m numbers; -.inf / .inf allowed, NaN not; lower <= upper
// elementwise. Absent: unconstrained (empty bounds).

#include <nlohmann/json.hpp>

#include "ddpd/config/yaml_reader.hpp"
#include "ddpd/model/control_bounds.hpp"

namespace ddpd::io {

// root: the problem's root mapping; m: the model's control dimension (sized: m is known).
void ReadConstraints(MapReader& root, int m, bool sized, ControlBounds& bounds);

// {"control": {"lower": [...], "upper": [...]}} with an infinite bound as the string "-.inf" or
// ".inf" (JSON has no infinity; YAML reads those strings back as the numbers).
nlohmann::json ToJson(const ControlBounds& bounds);

}  // namespace ddpd::io
