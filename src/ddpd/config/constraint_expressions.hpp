// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The path, terminal and rate constraints of the constraints: section, written as expressions in
// the model's names (the names an expression cost may use, delay() and lag() included):
//   path:     ["LHS <= RHS" | "LHS >= RHS" | "LHS == RHS" |
//              {expr: E, type: "<=" | ">=" | "==", soft: {weight: W > 0, penalty: l1 | l2}}]
//   terminal: the same forms, on the final window (no control)
//   rate:     {CONTROL: r > 0}: |u_i - u_{i-1}| <= r, u_{-1} from the control history
// Each compiles to a Constraint (model/path_constraint.hpp) whose function is lhs - rhs. The
// text form's function is the text with its two-character operator replaced by "-(" and a ")"
// appended: every column of LHS and RHS is unchanged, so an expression error names the column of
// the YAML scalar as a cost's does.

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "ddpd/config/registry/model_registry.hpp"
#include "ddpd/config/yaml_reader.hpp"
#include "ddpd/model/path_constraint.hpp"

namespace ddpd::io {

struct ConstraintEntry {
  bool map_form = false;  // {expr, type, soft}; else the text "LHS OP RHS"
  std::string text;       // as written: the whole text, or the map's expr
  std::string op;         // "<=", ">=" or "=="
  std::string function;   // what is compiled: lhs -( rhs), or expr
  SoftPenalty soft = SoftPenalty::kNone;
  double soft_weight = 0;
  // For outputs: the text (text form) or "E OP 0" (map form).
  std::string Name() const { return map_form ? text + " " + op + " 0" : text; }
};

struct RateLimit {
  std::string control;
  int index = 0;  // in the model's controls
  double limit = 0;
};

struct PathConstraintsConfig {
  std::vector<ConstraintEntry> path, terminal;
  std::vector<RateLimit> rate;  // in the model's control order
  bool any() const { return !path.empty() || !terminal.empty() || !rate.empty(); }
};

// The function texts of a raw constraints: section (each path and terminal expression as it is
// compiled, and u - lag(u, 1) per rate limit), for ModelConfig::cost_texts: an ode or discrete
// model then carries the past states and controls they read. Entries that do not parse add
// nothing (reading the section reports them).
std::vector<std::string> ConstraintTexts(const YAML::Node& constraints);

// Reads path, terminal and rate of the constraints section into out, logging every issue at its
// node. sized: the model was read (then every expression is compiled, to report its errors now).
void ReadPathConstraints(MapReader& constraints, const ModelConfig& model, bool sized,
                         PathConstraintsConfig& out);

// The constraints on `model`, path (kStates or kControls), then terminal, then the rate pairs.
// Throws expr::ExpressionError (a terminal constraint that reads a control is one, too).
std::vector<Constraint> CompileConstraints(const PathConstraintsConfig& config,
                                           const ModelConfig& model);

// Adds path, terminal and rate to the resolved constraints section.
void AddJson(const PathConstraintsConfig& config, nlohmann::json& constraints);

}  // namespace ddpd::io
