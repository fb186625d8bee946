// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// model.type ode | discrete: the user's own delayed system, written as expressions
// (src/ddpd/expr/), compiled once with exact first and second derivatives.
//   ode:      equations give dx/dt per state; dt and integrator (euler | rk4 | implicit_euler |
//             trapezoidal, the implicit ones with newton_tolerance and newton_max_iterations)
//             discretise it;
//             delay(name, seconds) and lag(name, steps) reach back.
//   discrete: equations give x_{i+1} per state (the paper's general form); lag(name, steps).
// Parameters are named constants (overridable with --set model.parameters.NAME=value).

#include <functional>
#include <utility>

#include "ddpd/config/registry/model_registry.hpp"
#include "ddpd/expr/expression_dynamics.hpp"
#include "ddpd/expr/expression_error.hpp"

namespace ddpd::io {

class ExpressionModelSpec final : public ModelSpec {
 public:
  expr::ModelSpec source;  // as read (names, parameter values, equation texts)
  std::shared_ptr<const expr::ExpressionDynamics> dynamics;

  std::shared_ptr<const DelayedDynamics> BuildDynamics(const ModelConfig&) const override {
    return dynamics;
  }
  void AddJson(const ModelConfig& model, nlohmann::json& json) const override;
  std::vector<std::string> StateNames(const ModelConfig&) const override { return source.states; }
  std::vector<std::string> ControlNames(const ModelConfig&) const override {
    return source.controls;
  }
};

// Reads `names` (a list of identifiers) for an expression model or cost; logs at node.
std::vector<std::string> ReadNameList(MapReader& section, const std::string& key, bool required);
// Reads a `parameters` mapping of name: number, in file order.
std::vector<expr::NamedValue> ReadParameters(MapReader& section, std::vector<YAML::Node>& nodes);
// Logs every issue of an expression error at the YAML node it belongs to. at(issue) gives the
// node and key path of the issue's piece.
void LogExpressionIssues(
    IssueLog& log, const expr::ExpressionError& error,
    const std::function<std::pair<YAML::Node, std::string>(const expr::ExpressionIssue&)>& at);

}  // namespace ddpd::io
