#include "ddpd/solver/options.hpp"

#include <cmath>
#include <sstream>

namespace ddpd {

std::vector<double> LineSearchOptions::DefaultAlphas() {
  std::vector<double> alphas;
  for (int i = 0; i <= 10; ++i) alphas.push_back(std::pow(10.0, -0.3 * i));
  return alphas;
}

std::string SolverOptions::Validate() const {
  std::ostringstream why;
  auto rule = [&](bool ok, const char* field, double value, const char* expected) {
    if (!ok) why << field << " = " << value << ": must be " << expected << "\n";
  };
  rule(max_iterations >= 1, "max_iterations", max_iterations, ">= 1");
  rule(cost_tolerance >= 0, "cost_tolerance", cost_tolerance, ">= 0");
  rule(step_tolerance >= 0, "step_tolerance", step_tolerance, ">= 0");
  const auto& reg = regularization;
  rule(reg.initial >= 0, "regularization.initial", reg.initial, ">= 0");
  rule(reg.factor > 1, "regularization.factor", reg.factor, "> 1");
  rule(reg.min > 0, "regularization.min", reg.min, "> 0");
  rule(reg.max > reg.min, "regularization.max", reg.max, "> regularization.min");
  const auto& ls = line_search;
  if (ls.type == LineSearchType::kFixed) {
    rule(ls.alpha > 0 && ls.alpha <= 1, "line_search.alpha", ls.alpha, "in (0, 1]");
  } else {
    if (ls.alphas.empty()) why << "line_search.alphas: must not be empty\n";
    for (double a : ls.alphas) rule(a > 0 && a <= 1, "line_search.alphas[]", a, "in (0, 1]");
  }
  return why.str();
}

const char* ToString(Method m) { return m == Method::kDdp ? "ddp" : "ilqr"; }
const char* ToString(Backend b) { return b == Backend::kStructured ? "structured" : "dense"; }
const char* ToString(RegularizationType t) {
  switch (t) {
    case RegularizationType::kState: return "state";
    case RegularizationType::kControl: return "control";
    case RegularizationType::kNone: return "none";
  }
  return "?";
}
const char* ToString(LineSearchType t) {
  return t == LineSearchType::kBacktracking ? "backtracking" : "fixed";
}

}  // namespace ddpd
