// SPDX-License-Identifier: BSD-3-Clause
// cost.type expression: a stage cost `stage:` in the current states, controls, parameters and t,
// and a terminal cost `terminal:` in the final states, parameters and t, with exact gradients and
// Hessians (src/ddpd/expr/expression_cost.hpp). The names are the model's: an ode or discrete
// model's states, controls and parameters; for a built-in model x1..xn and u1..um. lag() and
// delay() read the model's window: an ode or discrete model is compiled to carry what the cost
// reads (CostTextsOf, before the model section is read); a built-in model's window is its own.

#include "ddpd/config/registry/cost_types/expression.hpp"

#include "ddpd/config/problem_config.hpp"
#include "ddpd/config/registry/cost_registry.hpp"
#include "ddpd/config/registry/model_types/expression.hpp"
#include "ddpd/expr/expression_cost.hpp"

namespace ddpd::io {

expr::CostSpec ExpressionNamesOf(const ModelConfig& model) {
  expr::CostSpec names;
  if (const auto* expression = model.As<ExpressionModelSpec>()) {
    names.states = expression->source.states;
    names.controls = expression->source.controls;
    names.parameters = expression->source.parameters;
    names.model_is_expression = true;
    // delay() in seconds where the model's equations have it (ode): the same unit.
    names.dt = expression->source.dt;
    if (expression->dynamics && expression->dynamics->control_history())
      names.control_history = *expression->dynamics->control_history();
  } else {
    for (int s = 0; s < model.state_dim; ++s) names.states.push_back("x" + std::to_string(s + 1));
    for (int c = 0; c < model.control_dim; ++c)
      names.controls.push_back("u" + std::to_string(c + 1));
    names.dt = model.dt;
  }
  names.num_delays = model.delay_steps;
  return names;
}

namespace {

class ExpressionCostSpec final : public CostSpec {
 public:
  std::string stage, terminal;

  std::shared_ptr<const expr::ExpressionCost> Compile(const ModelConfig& model,
                                                      bool is_terminal) const {
    expr::CostSpec spec = ExpressionNamesOf(model);
    spec.expression = is_terminal ? terminal : stage;
    spec.terminal = is_terminal;
    return expr::CompileCost(spec);
  }
  std::shared_ptr<const WindowCost> BuildStage(const ModelConfig&,
                                               const ModelConfig& model) const override {
    return Compile(model, false);
  }
  std::shared_ptr<const WindowCost> BuildTerminal(const ModelConfig&,
                                                  const ModelConfig& model) const override {
    return Compile(model, true);
  }
  // A plant must offer the names the expressions use.
  std::string PlantIssue(const ProblemConfig&, const ModelConfig& model) const override {
    for (bool is_terminal : {false, true}) try {
        Compile(model, is_terminal);
      } catch (const expr::ExpressionError& e) {
        return "the cost's " + std::string(is_terminal ? "terminal" : "stage") +
               " expression does not fit this plant: " + e.issues().front().ToString();
      }
    return "";
  }
  nlohmann::json ToJson(const ModelConfig&) const override {
    return {{"type", "expression"}, {"stage", stage}, {"terminal", terminal}};
  }
};

std::shared_ptr<const CostSpec> Read(MapReader& cost, const ModelConfig& model, bool sized) {
  auto spec = std::make_shared<ExpressionCostSpec>();
  spec->stage = cost.String("stage", true).value_or("");
  spec->terminal = cost.String("terminal", false).value_or("0");
  // A missing stage is already reported; an empty one is compiled, to report it at its key.
  if (!sized || !model.spec || !cost.Has("stage")) return spec;
  for (bool is_terminal : {false, true}) {
    const char* key = is_terminal ? "terminal" : "stage";
    try {
      spec->Compile(model, is_terminal);
    } catch (const expr::ExpressionError& error) {
      const YAML::Node at = cost.Has(key) ? cost.Get(key) : cost.node();
      LogExpressionIssues(cost.log(), error, [&](const expr::ExpressionIssue&) {
        return std::pair<YAML::Node, std::string>{at, cost.PathOf(key)};
      });
    }
  }
  return spec;
}

}  // namespace

std::vector<std::string> ExpressionCostTexts(const YAML::Node& cost) {
  std::vector<std::string> texts;
  if (!cost.IsDefined() || !cost.IsMap()) return texts;
  bool expression = false;
  // By iteration: looking up an absent key of a const node gives a node that throws when asked.
  for (const auto& entry : cost) {
    if (!entry.first.IsScalar() || !entry.second.IsScalar()) continue;
    const std::string& key = entry.first.Scalar();
    if (key == "type") expression = entry.second.Scalar() == "expression";
    if (key == "stage" || key == "terminal") texts.push_back(entry.second.Scalar());
  }
  if (!expression) texts.clear();
  return texts;
}

const CostTypeEntry& ExpressionCostType() {
  static const CostTypeEntry entry{"expression", {"stage", "terminal"}, &Read};
  return entry;
}

}  // namespace ddpd::io
