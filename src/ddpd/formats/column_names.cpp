// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/formats/column_names.hpp"

namespace ddpd::io {

std::vector<std::string> NumberedNames(const char* prefix, int count) {
  std::vector<std::string> names;
  names.reserve(count);
  for (int r = 1; r <= count; ++r) names.push_back(prefix + std::to_string(r));
  return names;
}

ColumnNames NamesOf(const Problem& problem) {
  const int n = problem.dynamics->model_state_dim(), m = problem.control_dim();
  ColumnNames names;
  // Names of another size (a model the names were not made for) are not used: a column must
  // never be labelled with the wrong state.
  names.own = static_cast<int>(problem.state_names.size()) == n &&
              static_cast<int>(problem.control_names.size()) == m;
  names.states = names.own ? problem.state_names : NumberedNames("x", n);
  names.controls = names.own ? problem.control_names : NumberedNames("u", m);
  return names;
}

std::string PastControlName(const std::string& control, int lag) {
  return control + "[-" + std::to_string(lag) + "]";
}

}  // namespace ddpd::io
