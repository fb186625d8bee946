// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// cost.type expression (expression.cpp): what a model must know of the cost before it is read.

#include <string>
#include <vector>

#include "ddpd/config/yaml_reader.hpp"

namespace ddpd::io {

// The stage and terminal expressions of a raw `cost:` section of type expression (empty for any
// other type or shape): ModelConfig::cost_texts, set before the model section is read, so that an
// ode or discrete model carries the past states and controls the cost's lag() and delay() read.
std::vector<std::string> ExpressionCostTexts(const YAML::Node& cost);

}  // namespace ddpd::io
