// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/config/registry/model_types/expression.hpp"

#include <algorithm>
#include <map>

#include "ddpd/expr/expression_cost.hpp"
#include "ddpd/expr/expression_error.hpp"

namespace ddpd::io {

namespace {

// The ode integrators, by their config word; the implicit ones take the Newton keys.
constexpr EnumName<expr::ModelSpec::Method> kIntegrators[] = {
    {expr::ModelSpec::Method::kEuler, "euler"},
    {expr::ModelSpec::Method::kRk4, "rk4"},
    {expr::ModelSpec::Method::kImplicitEuler, "implicit_euler"},
    {expr::ModelSpec::Method::kTrapezoidal, "trapezoidal"}};
const char* IntegratorName(expr::ModelSpec::Method method) { return NameOf(kIntegrators, method); }
bool IsImplicit(expr::ModelSpec::Method method) {
  return method == expr::ModelSpec::Method::kImplicitEuler ||
         method == expr::ModelSpec::Method::kTrapezoidal;
}

}  // namespace

void ExpressionModelSpec::AddJson(const ModelConfig&, nlohmann::json& model) const {
  if (source.kind == expr::ModelSpec::Kind::kOde) {
    model["integrator"] = IntegratorName(source.method);
    if (IsImplicit(source.method)) {
      model["newton_tolerance"] = source.newton_tolerance;
      model["newton_max_iterations"] = source.newton_max_iterations;
    }
  }
  model["states"] = source.states;
  model["controls"] = source.controls;
  nlohmann::json parameters = nlohmann::json::object();
  for (const auto& p : source.parameters) parameters[p.name] = p.value;
  model["parameters"] = parameters;
  nlohmann::json equations = nlohmann::json::object();
  for (const auto& e : source.equations) equations[e.state] = e.text;
  model["equations"] = equations;
  // Only when set: the resolved config of a model without them reads as before.
  if (source.delay_interpolation == expr::ModelSpec::Interpolation::kCubic)
    model["delay_interpolation"] = "cubic";
  if (source.max_delay != 0) model["max_delay"] = source.max_delay;
}

std::vector<std::string> ReadNameList(MapReader& section, const std::string& key, bool required) {
  std::vector<std::string> names;
  const YAML::Node node = section.Get(key);
  if (!section.Has(key)) {
    if (required)
      section.log().Add(section.node(), section.PathOf(key),
                        "missing required key (expected a list of names)");
    return names;
  }
  if (!node.IsSequence()) {
    section.log().Add(node, section.PathOf(key),
                      "expected a list of names, e.g. [x1, x2], found " + Describe(node));
    return names;
  }
  for (size_t i = 0; i < node.size(); ++i) {
    if (!node[i].IsScalar()) {
      section.log().Add(node[i], section.PathOf(key) + "[" + std::to_string(i) + "]",
                        "expected a name, found " + Describe(node[i]));
      continue;
    }
    names.push_back(node[i].Scalar());
  }
  return names;
}

std::vector<expr::NamedValue> ReadParameters(MapReader& section, std::vector<YAML::Node>& nodes) {
  std::vector<expr::NamedValue> parameters;
  if (!section.Has("parameters")) return parameters;
  const YAML::Node node = section.Get("parameters");
  if (!node.IsMap()) {
    section.log().Add(node, section.PathOf("parameters"),
                      "expected a mapping of name: number, e.g. {a: 2.0}, found " + Describe(node));
    return parameters;
  }
  std::vector<std::string> declared;  // in the file (a key made by --set has no position)
  for (const auto& entry : node)
    if (!entry.first.Mark().is_null()) declared.push_back(entry.first.Scalar());
  for (const auto& entry : node) {
    const std::string name = entry.first.Scalar();
    // --set model.parameters.NAME=v changes a declared parameter; a new name is almost always a
    // typo (the sweep would run unchanged), as an unknown key is.
    if (entry.first.Mark().is_null()) {
      const std::string close = expr::ClosestName(name, declared);
      section.log().Add(
          entry.second, section.PathOf("parameters") + "." + name,
          "expected a parameter declared in the file's model.parameters (--set changes a "
          "value, it does not add a name), found the new name '" +
              name + "'" + (close.empty() ? "" : "; did you mean '" + close + "'?"));
      continue;
    }
    const auto value =
        ReadNumber(section.log(), entry.second, section.PathOf("parameters") + "." + name);
    if (!value) continue;
    parameters.push_back({name, *value});
    nodes.push_back(entry.second);
  }
  return parameters;
}

void LogExpressionIssues(
    IssueLog& log, const expr::ExpressionError& error,
    const std::function<std::pair<YAML::Node, std::string>(const expr::ExpressionIssue&)>& at) {
  for (const expr::ExpressionIssue& issue : error.issues()) {
    const auto [node, key] = at(issue);
    // found and hint quote the expression's text (a name may be huge): excerpts of them.
    std::string message = "expected " + issue.expected + ", found " + Excerpt(issue.found, 160);
    if (issue.column > 0)
      message = "column " + std::to_string(issue.column) + " of the expression: " + message;
    if (!issue.hint.empty()) message += "; " + Excerpt(issue.hint, 240);
    log.Add(node, key, message);
  }
}

namespace {

ModelSizesKnown Read(MapReader& section, ModelConfig& m, expr::ModelSpec::Kind kind) {
  const size_t issues_before = section.log().issues().size();
  auto spec = std::make_shared<ExpressionModelSpec>();
  expr::ModelSpec& s = spec->source;
  s.kind = kind;
  const bool ode = kind == expr::ModelSpec::Kind::kOde;
  const bool dt_usable = ReadTimeStep(section, m, /*required=*/ode, 1.0);
  s.dt = ode ? m.dt : 0.0;
  if (ode) {
    s.method = section.Choice("integrator", kIntegrators, false).value_or(s.method);
    // Read whatever the integrator: switching it (--set model.integrator=euler) keeps the file
    // valid; euler and rk4 do not use them.
    s.newton_tolerance = NumberIn(section, "newton_tolerance", s.newton_tolerance, 0, true);
    s.newton_max_iterations = static_cast<int>(
        IntegerIn(section, "newton_max_iterations", s.newton_max_iterations, 1, 1000));
  } else if (section.Has("integrator")) {
    section.log().Add(section.Get("integrator"), section.PathOf("integrator"),
                      "expected no integrator (a discrete model gives x_{i+1} itself), found " +
                          Describe(section.Get("integrator")));
  }
  if (section.Has("delay_interpolation") &&
      section.Choice("delay_interpolation", {"linear", "cubic"}, false).value_or("linear") ==
          "cubic")
    s.delay_interpolation = expr::ModelSpec::Interpolation::kCubic;
  if (section.Has("max_delay"))
    if (const auto v =
            ReadNumber(section.log(), section.Get("max_delay"), section.PathOf("max_delay")))
      s.max_delay = *v;
  s.states = ReadNameList(section, "states", true);
  s.controls = ReadNameList(section, "controls", true);
  std::vector<YAML::Node> parameter_nodes;
  s.parameters = ReadParameters(section, parameter_nodes);
  const YAML::Node equations = section.Get("equations");
  std::map<std::string, YAML::Node> equation_nodes, equation_keys;
  if (!section.Has("equations")) {
    section.log().Add(
        section.node(), section.PathOf("equations"),
        std::string("missing required key (expected a mapping state: expression of ") +
            (ode ? "dx/dt" : "x_{i+1}") + " for every state)");
  } else if (!equations.IsMap()) {
    section.log().Add(equations, section.PathOf("equations"),
                      "expected a mapping state: expression, found " + Describe(equations));
  } else {
    for (const auto& entry : equations) {
      const std::string state = entry.first.Scalar();
      if (!entry.second.IsScalar()) {
        section.log().Add(entry.second, section.PathOf("equations") + "." + state,
                          "expected an expression (a string), found " + Describe(entry.second));
        continue;
      }
      s.equations.push_back({state, entry.second.Scalar()});
      equation_nodes[state] = entry.second;
      equation_keys[state] = entry.first;
      section.log().Remember(entry.second, section.PathOf("equations") + "." + state);
    }
  }
  // In the order of `states`, whatever the mapping's order: the order the equations are
  // compiled in decides the last bits of the results, and the resolved config writes the
  // mapping sorted by name, so it must read back as the same model.
  const auto rank = [&s](const expr::Equation& e) {
    return std::find(s.states.begin(), s.states.end(), e.state) - s.states.begin();
  };
  std::stable_sort(s.equations.begin(), s.equations.end(),
                   [&](const auto& a, const auto& b) { return rank(a) < rank(b); });
  m.state_dim = static_cast<int>(s.states.size());
  m.control_dim = static_cast<int>(s.controls.size());
  if (section.log().issues().size() != issues_before || !dt_usable) return {};
  // The lags an expression cost on this model reads: the model carries them too.
  if (!m.cost_texts.empty()) {
    const expr::CostLags lags =
        expr::ScanCostLags(m.cost_texts, s.states, s.controls, s.parameters, s.dt);
    s.min_window = lags.state_window;
    s.control_history_lags = lags.control_lags;
  }
  try {
    spec->dynamics = expr::CompileModel(s);
  } catch (const expr::ExpressionError& error) {
    LogExpressionIssues(
        section.log(), error,
        [&](const expr::ExpressionIssue& issue) -> std::pair<YAML::Node, std::string> {
          const auto item = [&](const char* key) -> std::pair<YAML::Node, std::string> {
            const YAML::Node list = section.Get(key);
            if (issue.index >= 0 && list.IsSequence() &&
                issue.index < static_cast<int>(list.size()))
              return {list[issue.index],
                      section.PathOf(key) + "[" + std::to_string(issue.index) + "]"};
            return {list, section.PathOf(key)};
          };
          switch (issue.part) {
            case expr::Part::kEquation:
              // An equation for an unknown state: the key is wrong, not the expression.
              if (std::find(s.states.begin(), s.states.end(), issue.name) == s.states.end() &&
                  equation_keys.count(issue.name))
                return {equation_keys[issue.name], section.PathOf("equations") + "." + issue.name};
              if (const auto found = equation_nodes.find(issue.name); found != equation_nodes.end())
                return {found->second, section.PathOf("equations") + "." + issue.name};
              return {equations, section.PathOf("equations")};
            case expr::Part::kStateName:
              return item("states");
            case expr::Part::kControlName:
              return item("controls");
            case expr::Part::kParameterName:
              if (issue.index >= 0 && issue.index < static_cast<int>(parameter_nodes.size()))
                return {parameter_nodes[issue.index],
                        section.PathOf("parameters") + "." + issue.name};
              return {section.Get("parameters"), section.PathOf("parameters")};
            case expr::Part::kModel:  // the integrator's own keys
              if (section.Has(issue.name))
                return {section.Get(issue.name), section.PathOf(issue.name)};
              return {section.node(), section.PathOf("equations")};
            default:
              return {section.node(), section.PathOf("equations")};
          }
        });
    return {true, false};
  }
  m.delay_steps = spec->dynamics->num_delays();
  m.delay = m.delay_steps * m.dt;
  m.spec = spec;
  return {true, true};
}

ModelSizesKnown ReadOde(MapReader& section, ModelConfig& m) {
  return Read(section, m, expr::ModelSpec::Kind::kOde);
}
ModelSizesKnown ReadDiscrete(MapReader& section, ModelConfig& m) {
  return Read(section, m, expr::ModelSpec::Kind::kDiscrete);
}

}  // namespace

const ModelTypeEntry& OdeModelType() {
  static const ModelTypeEntry entry{
      "ode",
      {"dt", "integrator", "newton_tolerance", "newton_max_iterations", "states", "controls",
       "parameters", "equations", "delay_interpolation", "max_delay"},
      false,
      &ReadOde};
  return entry;
}

const ModelTypeEntry& DiscreteModelType() {
  static const ModelTypeEntry entry{
      "discrete",
      {"dt", "states", "controls", "parameters", "equations", "delay_interpolation", "max_delay"},
      false,
      &ReadDiscrete};
  return entry;
}

}  // namespace ddpd::io
