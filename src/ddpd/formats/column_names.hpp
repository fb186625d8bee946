// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The names outputs give a problem's states and controls: the model's own (an `ode` or
// `discrete` model's `states` and `controls`), else x1..xn and u1..um, so that the outputs of
// built-in models keep their columns. Past controls carried in the state (ControlHistory) are
// not states of the model: outputs show the model_state_dim() states and name a gain on
// u_{i-l}[c] after the control and its lag, "v[-3]".

#include <string>
#include <vector>

#include "ddpd/model/problem.hpp"

namespace ddpd::io {

struct ColumnNames {
  std::vector<std::string> states;    // model_state_dim() entries
  std::vector<std::string> controls;  // control_dim() entries
  bool own = false;                   // the model's own names (not x1.., u1..)
};

ColumnNames NamesOf(const Problem& problem);

// u1..um: what a control is called without a name of its own.
std::vector<std::string> NumberedNames(const char* prefix, int count);

// u_{i-lag}[control] as outputs name it: "v[-3]" (lag >= 1).
std::string PastControlName(const std::string& control, int lag);

}  // namespace ddpd::io
