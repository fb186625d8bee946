// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// cost.type expression (expression.cpp): what a model must know of the cost before it is read.

#include <string>
#include <vector>

#include "ddpd/config/yaml_reader.hpp"
#include "ddpd/expr/expression_cost.hpp"

namespace ddpd::io {

// The stage and terminal expressions of a raw `cost:` section of type expression (empty for any
// other type or shape): ModelConfig::cost_texts, set before the model section is read, so that an
// ode or discrete model carries the past states and controls the cost's lag() and delay() read.
std::vector<std::string> ExpressionCostTexts(const YAML::Node& cost);

struct ModelConfig;
// The names an expression (a cost's or a constraint's) may use on `model`, with its window and
// the past controls it carries: an ode or discrete model's own names; x1..xn and u1..um for a
// built-in model. The spec's expression and terminal are left for the caller.
expr::CostSpec ExpressionNamesOf(const ModelConfig& model);

}  // namespace ddpd::io
