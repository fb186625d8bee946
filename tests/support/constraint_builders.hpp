// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Constraints for tests built in C++: an expression (lhs - rhs) in a problem's names compiled by
// expr::CompileCost into the stage and terminal WindowCosts a Constraint holds, as a config's
// constraints section does.

#include <memory>
#include <string>
#include <vector>

#include "ddpd/expr/expression_cost.hpp"
#include "ddpd/model/problem.hpp"

namespace ddpd::test {

// The names of problem's states and controls: its own, or x1..xn and u1..um.
inline std::vector<std::string> StateNames(const Problem& problem) {
  if (!problem.state_names.empty()) return problem.state_names;
  std::vector<std::string> names;
  for (int s = 0; s < problem.dynamics->model_state_dim(); ++s)
    names.push_back("x" + std::to_string(s + 1));
  return names;
}

inline std::vector<std::string> ControlNames(const Problem& problem) {
  if (!problem.control_names.empty()) return problem.control_names;
  std::vector<std::string> names;
  for (int c = 0; c < problem.control_dim(); ++c) names.push_back("u" + std::to_string(c + 1));
  return names;
}

// A stage (terminal: false) or terminal cost written as an expression in problem's names.
// model_is_expression: whether problem's dynamics is an expression model (a built-in one
// carries no past controls). Throws ExpressionError.
inline std::shared_ptr<const expr::ExpressionCost> ExpressionCostIn(const Problem& problem,
                                                                    const std::string& expression,
                                                                    bool terminal,
                                                                    bool model_is_expression) {
  expr::CostSpec spec;
  spec.states = StateNames(problem);
  spec.controls = ControlNames(problem);
  spec.expression = expression;
  spec.terminal = terminal;
  spec.num_delays = problem.num_delays();
  spec.dt = problem.time_step;
  spec.model_is_expression = model_is_expression;
  if (const ControlHistory* h = problem.dynamics->control_history()) spec.control_history = *h;
  return expr::CompileCost(spec);
}

// g = sign * expression, imposed at steps.
inline Constraint ExpressionConstraint(const Problem& problem, const std::string& expression,
                                       ConstraintSteps steps,
                                       ConstraintType type = ConstraintType::kInequality,
                                       double sign = 1.0, bool model_is_expression = false) {
  Constraint c;
  c.name = expression;
  c.type = type;
  c.steps = steps;
  c.sign = sign;
  std::shared_ptr<const expr::ExpressionCost> stage, terminal;
  if (steps != ConstraintSteps::kTerminal)
    stage = ExpressionCostIn(problem, expression, false, model_is_expression);
  if (steps != ConstraintSteps::kControls)
    terminal = ExpressionCostIn(problem, expression, true, model_is_expression);
  const expr::ExpressionCost& any = stage ? *stage : *terminal;
  c.blocks = any.gradient_blocks();
  c.reads_controls = any.reads_controls();
  c.stage = stage;
  c.terminal = terminal;
  return c;
}

}  // namespace ddpd::test
