// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/config/constraint_expressions.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "ddpd/config/registry/cost_types/expression.hpp"
#include "ddpd/config/registry/model_types/expression.hpp"
#include "ddpd/expr/expression_cost.hpp"

namespace ddpd::io {
namespace {

constexpr const char* kNotARelation =
    "not an inequality or equality: write LHS <= RHS, LHS >= RHS or LHS == RHS";

// "LHS OP RHS" split at its one relation. The expression language has no <, > or =, so every
// such character belongs to a relation. Returns "" and sets op and function, or the reason the
// text is not one relation with its 1-based column (0: none).
std::string SplitRelation(const std::string& text, std::string& op, std::string& function,
                          int& column) {
  std::vector<std::size_t> relations;
  int depth = 0;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    depth += c == '(' ? 1 : c == ')' ? -1 : 0;
    if (c != '<' && c != '>' && c != '=') continue;
    if (i + 1 < text.size() && text[i + 1] == '=') {
      // Inside parentheses "-(" would not subtract the whole right side: -(a <= b) is not a.
      if (depth != 0) {
        column = static_cast<int>(i) + 1;
        return "found '" + text.substr(i, 2) + "' inside parentheses";
      }
      relations.push_back(i++);
      continue;
    }
    column = static_cast<int>(i) + 1;
    return std::string("found a lone '") + c + "'" +
           (c == '=' ? " (an equality is ==)"
                     : " (a strict inequality: write " + std::string(1, c) + "=)");
  }
  if (relations.empty()) {
    column = 0;
    return "found no <=, >= or ==";
  }
  const std::size_t at = relations.front();
  op = text.substr(at, 2);
  if (relations.size() > 1) {
    column = static_cast<int>(relations[1]) + 1;
    return "found a second relation '" + text.substr(relations[1], 2) +
           "' (write one constraint per relation)";
  }
  const auto blank = [](const std::string& s) {
    return s.find_first_not_of(" \t\r\n") == std::string::npos;
  };
  column = static_cast<int>(at) + 1;
  if (blank(text.substr(0, at))) return "found nothing left of '" + op + "'";
  // "a + <= b" would read as a + -(b): the left side must end in an operand.
  const char last = text[text.find_last_not_of(" \t\r\n", at - 1)];
  if (std::string("+-*/^,").find(last) != std::string::npos)
    return "found '" + std::string(1, last) + "' at the end of the left side";
  if (blank(text.substr(at + 2))) return "found nothing right of '" + op + "'";
  function = text;
  function.replace(at, 2, "-(");
  function += ")";
  return "";
}

// r exactly, as the expression lexer reads it back.
std::string ExactNumber(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.17g", value);
  return buffer;
}

std::string RateFunction(const RateLimit& rate, bool rising) {
  const std::string& u = rate.control;
  const std::string difference = rising ? u + " - lag(" + u + ", 1)" : "lag(" + u + ", 1) - " + u;
  return difference + " -(" + ExactNumber(rate.limit) + ")";
}

std::string RateName(const RateLimit& rate, bool rising) {
  const std::string& u = rate.control;
  const std::string difference = rising ? u + " - lag(" + u + ", 1)" : "lag(" + u + ", 1) - " + u;
  return "rate " + u + ": " + difference + " <= " + DescribeNumber(rate.limit);
}

void SetRelation(const std::string& op, Constraint& c) {
  c.type = op == "==" ? ConstraintType::kEquality : ConstraintType::kInequality;
  c.sign = op == ">=" ? -1.0 : 1.0;
}

// A terminal window has no control: say so in the constraint's terms, not a terminal cost's.
expr::ExpressionError AsTerminalConstraintError(const expr::ExpressionError& error) {
  std::vector<expr::ExpressionIssue> issues = error.issues();
  for (auto& issue : issues)
    if (issue.expected.rfind("no control in", 0) == 0)
      issue.expected =
          "no control (a terminal constraint cannot read a control: at i = N there is none)";
  return expr::ExpressionError(std::move(issues));
}

Constraint CompileEntry(const ConstraintEntry& entry, bool terminal, expr::CostSpec spec) {
  Constraint c;
  c.name = entry.Name();
  SetRelation(entry.op, c);
  c.soft = entry.soft;
  c.soft_weight = entry.soft_weight;
  spec.expression = entry.function;
  if (terminal) {
    spec.terminal = true;
    std::shared_ptr<const expr::ExpressionCost> f;
    try {
      f = expr::CompileCost(spec);
    } catch (const expr::ExpressionError& error) {
      throw AsTerminalConstraintError(error);
    }
    c.steps = ConstraintSteps::kTerminal;
    c.blocks = f->gradient_blocks();
    c.terminal = f;
    return c;
  }
  spec.terminal = false;
  const auto stage = expr::CompileCost(spec);
  c.stage = stage;
  c.blocks = stage->gradient_blocks();
  c.reads_controls = stage->reads_controls();
  c.steps = ConstraintSteps::kControls;
  if (c.reads_controls) return c;
  // On the states alone it holds at i = 1..N, the last on the terminal window. A past control
  // (lag(u, l)) has no terminal form: such a constraint holds with the controls, i = 0..N-1.
  spec.terminal = true;
  try {
    c.terminal = expr::CompileCost(spec);
    c.steps = ConstraintSteps::kStates;
  } catch (const expr::ExpressionError&) {
  }
  return c;
}

Constraint CompileRate(const RateLimit& rate, bool rising, expr::CostSpec spec) {
  ConstraintEntry entry;
  entry.op = "<=";
  entry.function = RateFunction(rate, rising);
  entry.text = RateName(rate, rising);
  return CompileEntry(entry, false, std::move(spec));
}

// One entry of path: or terminal: (a text or a map); false when it is not usable.
bool ReadEntry(IssueLog& log, const YAML::Node& node, const std::string& path,
               ConstraintEntry& entry, YAML::Node& expression_node, std::string& expression_path) {
  log.Remember(node, path);
  if (node.IsScalar()) {
    entry.text = node.Scalar();
    int column = 0;
    const std::string why = SplitRelation(entry.text, entry.op, entry.function, column);
    if (!why.empty()) {
      log.Add(node, path,
              (column > 0 ? "column " + std::to_string(column) + " of the expression: " : "") +
                  kNotARelation + "; " + why + " in " + Quoted(entry.text));
      return false;
    }
    expression_node = node;
    expression_path = path;
    return true;
  }
  if (!node.IsMap()) {
    log.Add(node, path,
            "expected a constraint \"LHS <= RHS\" (or >=, ==) or {expr: E, type: \"<=\", soft: "
            "{weight: W}}, found " +
                Describe(node));
    return false;
  }
  MapReader map(log, node, path);
  bool ok = true;
  if (auto e = map.String("expr", true)) {
    entry.map_form = true;
    entry.text = *e;
    entry.function = *e;
    expression_node = map.Get("expr");
    expression_path = map.PathOf("expr");
  } else {
    ok = false;
  }
  if (auto type = map.Choice("type", {"<=", ">=", "=="}, true))
    entry.op = *type;
  else
    ok = false;
  if (map.Has("soft")) {
    MapReader soft = map.Map("soft");
    if (auto weight = soft.Number("weight", true)) {
      if (!(*weight > 0) || !std::isfinite(*weight)) {
        log.Add(soft.Get("weight"), soft.PathOf("weight"),
                "expected a weight > 0 (finite), found " + DescribeNumber(*weight));
        ok = false;
      }
      entry.soft_weight = *weight;
    } else {
      ok = false;
    }
    const auto penalty = soft.Choice("penalty", {"l1", "l2"}, false);
    if (soft.Has("penalty") && !penalty) ok = false;
    entry.soft = penalty.value_or("l1") == "l2" ? SoftPenalty::kL2 : SoftPenalty::kL1;
    soft.Finish();
  }
  map.Finish();
  return ok;
}

struct Located {
  YAML::Node node;
  std::string path;
};

void ReadEntries(MapReader& constraints, const std::string& key, std::vector<ConstraintEntry>& out,
                 std::vector<Located>& where) {
  if (!constraints.Has(key)) return;
  const YAML::Node list = constraints.Get(key);
  const std::string path = constraints.PathOf(key);
  if (!list.IsSequence()) {
    constraints.log().Add(
        list, path, "expected a list of constraints (- LHS <= RHS, ...), found " + Describe(list));
    return;
  }
  for (std::size_t e = 0; e < list.size(); ++e) {
    ConstraintEntry entry;
    Located at;
    if (ReadEntry(constraints.log(), list[e], path + "[" + std::to_string(e) + "]", entry, at.node,
                  at.path)) {
      out.push_back(std::move(entry));
      where.push_back(std::move(at));
    }
  }
}

void ReadRates(MapReader& constraints, const ModelConfig& model, bool sized,
               std::vector<RateLimit>& out, std::vector<Located>& where) {
  if (!constraints.Has("rate")) return;
  IssueLog& log = constraints.log();
  const YAML::Node node = constraints.Get("rate");
  MapReader rate(log, node, constraints.PathOf("rate"));  // reports a non-mapping, and repeats
  if (!node.IsMap()) return;
  const bool expression_model = model.As<ExpressionModelSpec>() != nullptr;
  const std::vector<std::string> controls = ExpressionNamesOf(model).controls;
  for (const auto& item : node) {
    if (!item.first.IsScalar()) continue;
    const std::string name = item.first.Scalar();
    const std::string path = rate.PathOf(name);
    const YAML::Node value = rate.Get(name);
    log.Remember(value, path);
    bool ok = true;
    if (sized && model.spec && !expression_model) {
      log.Add(item.first, path,
              "expected no rate limit on a " + model.type +
                  " model: a rate limit reads the past control u_{i-1}, and only expression "
                  "models (type ode or discrete) carry past controls");
      ok = false;
    } else if (sized && model.spec &&
               std::find(controls.begin(), controls.end(), name) == controls.end()) {
      std::string known;
      for (const auto& c : controls) known += (known.empty() ? "" : ", ") + c;
      std::string message =
          "expected a control of the model (" + known + "), found " + Quoted(name);
      const std::string close = ClosestMatch(name, controls);
      if (!close.empty()) message += " (did you mean '" + close + "'?)";
      log.Add(item.first, path, message);
      ok = false;
    }
    const auto limit = ReadNumber(log, value, path);
    if (limit && (!(*limit > 0) || !std::isfinite(*limit))) {
      log.Add(value, path,
              "expected a rate limit r > 0 (|u_i - u_{i-1}| <= r at every step), found " +
                  DescribeNumber(*limit));
      ok = false;
    }
    if (!ok || !limit) continue;
    const int index =
        static_cast<int>(std::find(controls.begin(), controls.end(), name) - controls.begin());
    out.push_back({name, index, *limit});
    where.push_back({item.first, path});
  }
  rate.Finish();
  // The model's control order: the resolved config writes the mapping sorted by name, and must
  // read back as the same constraints in the same order.
  std::vector<std::size_t> order(out.size());
  for (std::size_t r = 0; r < order.size(); ++r) order[r] = r;
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return out[a].index < out[b].index; });
  std::vector<RateLimit> sorted;
  std::vector<Located> sorted_where;
  for (std::size_t r : order) {
    sorted.push_back(out[r]);
    sorted_where.push_back(where[r]);
  }
  out = std::move(sorted);
  where = std::move(sorted_where);
}

// A raw node's scalar child key, if any (never inserts).
YAML::Node Child(const YAML::Node& map, const std::string& key) {
  if (!map.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
  for (const auto& entry : map)
    if (entry.first.IsScalar() && entry.first.Scalar() == key) return entry.second;
  return YAML::Node(YAML::NodeType::Undefined);
}

}  // namespace

std::vector<std::string> ConstraintTexts(const YAML::Node& constraints) {
  std::vector<std::string> texts;
  for (const char* key : {"path", "terminal"}) {
    const YAML::Node list = Child(constraints, key);
    if (!list.IsSequence()) continue;
    for (const auto& item : list) {
      if (item.IsScalar()) {
        std::string op, function;
        int column = 0;
        if (SplitRelation(item.Scalar(), op, function, column).empty()) texts.push_back(function);
      } else if (const YAML::Node e = Child(item, "expr"); e.IsScalar()) {
        texts.push_back(e.Scalar());
      }
    }
  }
  const YAML::Node rate = Child(constraints, "rate");
  if (rate.IsMap())
    for (const auto& item : rate)
      if (item.first.IsScalar()) {
        const std::string& u = item.first.Scalar();
        texts.push_back(u + " - lag(" + u + ", 1)");
      }
  return texts;
}

void ReadPathConstraints(MapReader& constraints, const ModelConfig& model, bool sized,
                         PathConstraintsConfig& out) {
  std::vector<Located> path_at, terminal_at, rate_at;
  ReadEntries(constraints, "path", out.path, path_at);
  ReadEntries(constraints, "terminal", out.terminal, terminal_at);
  ReadRates(constraints, model, sized, out.rate, rate_at);
  if (!sized || !model.spec) return;
  // Compiled now, each on its own, so that every error is reported at its expression.
  const expr::CostSpec names = ExpressionNamesOf(model);
  const auto log_at = [&constraints](const expr::ExpressionError& error, const Located& at) {
    LogExpressionIssues(constraints.log(), error, [&at](const expr::ExpressionIssue&) {
      return std::pair<YAML::Node, std::string>{at.node, at.path};
    });
  };
  for (bool terminal : {false, true}) {
    const auto& entries = terminal ? out.terminal : out.path;
    const auto& at = terminal ? terminal_at : path_at;
    for (std::size_t e = 0; e < entries.size(); ++e) try {
        CompileEntry(entries[e], terminal, names);
      } catch (const expr::ExpressionError& error) {
        log_at(error, at[e]);
      }
  }
  for (std::size_t r = 0; r < out.rate.size(); ++r)
    for (bool rising : {true, false}) try {
        CompileRate(out.rate[r], rising, names);
      } catch (const expr::ExpressionError& error) {
        log_at(error, rate_at[r]);
        break;
      }
}

std::vector<Constraint> CompileConstraints(const PathConstraintsConfig& config,
                                           const ModelConfig& model) {
  std::vector<Constraint> constraints;
  if (!config.any()) return constraints;
  const expr::CostSpec names = ExpressionNamesOf(model);
  for (const auto& entry : config.path) constraints.push_back(CompileEntry(entry, false, names));
  for (const auto& entry : config.terminal) constraints.push_back(CompileEntry(entry, true, names));
  for (const auto& rate : config.rate)
    for (bool rising : {true, false}) constraints.push_back(CompileRate(rate, rising, names));
  return constraints;
}

void AddJson(const PathConstraintsConfig& config, nlohmann::json& constraints) {
  const auto list = [](const std::vector<ConstraintEntry>& entries) {
    nlohmann::json items = nlohmann::json::array();
    for (const auto& e : entries) {
      if (!e.map_form) {
        items.push_back(e.text);
        continue;
      }
      nlohmann::json item = {{"expr", e.text}, {"type", e.op}};
      if (e.soft != SoftPenalty::kNone)
        item["soft"] = {{"weight", e.soft_weight},
                        {"penalty", e.soft == SoftPenalty::kL2 ? "l2" : "l1"}};
      items.push_back(item);
    }
    return items;
  };
  constraints["path"] = list(config.path);
  constraints["terminal"] = list(config.terminal);
  nlohmann::json rate = nlohmann::json::object();
  for (const auto& r : config.rate) rate[r.control] = r.limit;
  constraints["rate"] = rate;
}

}  // namespace ddpd::io
