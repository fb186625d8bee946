// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/solver/options.hpp"

#include <cmath>
#include <sstream>

namespace ddpd {

std::vector<double> LineSearchOptions::DefaultAlphas() {
  std::vector<double> alphas;
  for (int i = 0; i <= 10; ++i) alphas.push_back(std::pow(10.0, -0.3 * i));
  return alphas;
}

std::vector<SolverOptions::Issue> SolverOptions::Issues() const {
  std::vector<Issue> issues;
  auto rule = [&](bool ok, const char* field, double value, const char* expected) {
    if (!ok) issues.push_back({field, expected, value});
  };
  rule(max_iterations >= 0, "max_iterations", max_iterations, "an integer >= 0");
  rule(time_limit >= 0 && std::isfinite(time_limit), "time_limit", time_limit,
       "a number of seconds >= 0 (0: no limit)");
  rule(cost_tolerance >= 0, "cost_tolerance", cost_tolerance, "a number >= 0");
  rule(step_tolerance >= 0, "step_tolerance", step_tolerance, "a number >= 0");
  rule(kkt_tolerance >= 0, "kkt_tolerance", kkt_tolerance, "a number >= 0");
  rule(stationarity_tolerance >= 0, "stationarity_tolerance", stationarity_tolerance,
       "a number >= 0");
  const auto& reg = regularization;
  rule(reg.initial >= 0, "regularization.initial", reg.initial, "a number >= 0");
  rule(reg.factor >= RegularizationOptions::kMinFactor, "regularization.factor", reg.factor,
       "a number >= 1.01");
  rule(reg.min > 0, "regularization.min", reg.min, "a number > 0");
  rule(reg.max > reg.min, "regularization.max", reg.max, "a number > regularization.min");
  const auto& ls = line_search;
  if (ls.type == LineSearchType::kFixed) {
    rule(ls.alpha > 0 && ls.alpha <= 1, "line_search.alpha", ls.alpha, "a number in (0, 1]");
  } else {
    rule(!ls.alphas.empty(), "line_search.alphas", 0, "a non-empty list");
    for (double a : ls.alphas)
      rule(a > 0 && a <= 1, "line_search.alphas", a, "every entry in (0, 1]");
    rule(ls.max_alpha >= 1 && ls.max_alpha <= 1024, "line_search.max_alpha", ls.max_alpha,
         "a number in [1, 1024]");
  }
  const auto& con = constraints;
  rule(con.tolerance > 0, "constraints.tolerance", con.tolerance, "a number > 0");
  rule(con.initial_penalty > 0, "constraints.initial_penalty", con.initial_penalty, "a number > 0");
  rule(con.penalty_factor >= 1, "constraints.penalty_factor", con.penalty_factor, "a number >= 1");
  rule(con.max_penalty >= con.initial_penalty, "constraints.max_penalty", con.max_penalty,
       "a number >= constraints.initial_penalty");
  rule(con.max_outer >= 1, "constraints.max_outer", con.max_outer, "an integer >= 1");
  rule(con.violation_ratio > 0 && con.violation_ratio < 1, "constraints.violation_ratio",
       con.violation_ratio, "a number in (0, 1)");
  return issues;
}

std::string SolverOptions::Validate() const {
  std::ostringstream why;
  for (const auto& issue : Issues())
    why << issue.field << " = " << issue.found << ": must be " << issue.expected << "\n";
  return why.str();
}

}  // namespace ddpd
