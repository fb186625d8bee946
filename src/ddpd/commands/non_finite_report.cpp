// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/commands/non_finite_report.hpp"

#include <fmt/format.h>

#include <cmath>
#include <vector>

#include "ddpd/config/registry/model_types/expression.hpp"

namespace ddpd::commands {
namespace {

std::vector<std::string> Names(std::vector<std::string> names, const char* prefix, int count) {
  if (static_cast<int>(names.size()) == count) return names;
  names.clear();
  for (int r = 1; r <= count; ++r) names.push_back(prefix + std::to_string(r));
  return names;
}

// A value that is not finite as the message says it.
std::string Text(double v) { return std::isnan(v) ? "NaN" : v > 0 ? "inf" : "-inf"; }

// What the config calls the model's parts.
struct Naming {
  std::vector<std::string> states, controls, equations;  // equations: "" for a built-in model
  std::string model, stage, terminal;
};

Naming NamingOf(const io::ProblemConfig& config, int n, int m) {
  Naming naming;
  const io::ModelConfig& model = config.model;
  naming.model = "the " + model.type + " model";
  std::vector<std::string> states, controls;
  if (model.spec) states = model.spec->StateNames(model);
  if (const auto* expression = model.As<io::ExpressionModelSpec>()) {
    controls = expression->source.controls;
    naming.equations.assign(n, "");
    for (const auto& e : expression->source.equations)
      for (int r = 0; r < n && r < static_cast<int>(expression->source.states.size()); ++r)
        if (expression->source.states[r] == e.state) naming.equations[r] = e.text;
  }
  naming.states = Names(states, "x", n);
  naming.controls = Names(controls, "u", m);
  naming.equations.resize(n);
  if (config.cost.spec) {
    const nlohmann::json cost = config.cost.spec->ToJson(config.model);
    const auto text = [&](const char* key) {
      return cost.contains(key) && cost[key].is_string() ? cost[key].get<std::string>() : "";
    };
    naming.stage = text("stage");
    naming.terminal = text("terminal");
  }
  return naming;
}

std::string Equation(const Naming& naming, int r) {
  return naming.equations[r].empty()
             ? naming.model + "'s equation of " + naming.states[r]
             : "model equation " + naming.states[r] + ": " + naming.equations[r];
}

std::string CostName(const Naming& naming, bool terminal) {
  const std::string& text = terminal ? naming.terminal : naming.stage;
  return std::string("the ") + (terminal ? "terminal" : "stage") + " cost" +
         (text.empty() ? "" : " " + text);
}

// "step 3 (t = 0.3; x1 = 0, x2 = 1, u = 0.5)", at most 8 states.
std::string At(const Naming& naming, int i, const WindowView& w, const double* u) {
  std::string text = fmt::format("step {} (t = {}; ", i, w.time());
  const int n = w.state_dim();
  for (int r = 0; r < n && r < 8; ++r)
    text += fmt::format("{}{} = {}", r ? ", " : "", naming.states[r], w.block(0)[r]);
  if (n > 8) text += ", ...";
  if (u)
    for (size_t c = 0; c < naming.controls.size(); ++c)
      text += fmt::format(", {} = {}", naming.controls[c], u[c]);
  return text + ")";
}

// The variable of column c of a stacked derivative (x^{a_0}, ..., x^{a_{A-1}}, u).
std::string Variable(const Naming& naming, const std::vector<int>& active, int n, int c) {
  const int blocks = static_cast<int>(active.size());
  if (c >= blocks * n) return naming.controls[c - blocks * n];
  const int lag = active[c / n];
  const std::string& name = naming.states[c % n];
  return lag == 0 ? name : "lag(" + name + ", " + std::to_string(lag) + ")";
}

// The first entry of v that is not finite, or -1.
template <class V>
Eigen::Index FirstNonFinite(const V& v) {
  for (Eigen::Index e = 0; e < v.size(); ++e)
    if (!std::isfinite(v.data()[e])) return e;
  return -1;
}

}  // namespace

bool SolutionFinite(const Trajectory& trajectory, const Policy& policy) {
  if (!trajectory.states.allFinite() || !trajectory.controls.allFinite() ||
      !policy.feedforward.allFinite())
    return false;
  for (const Matrix& gain : policy.gains)
    if (!gain.allFinite()) return false;
  return true;
}

std::string DescribeNonFinite(const io::ProblemConfig& config, const Problem& problem,
                              const Trajectory& trajectory) {
  const int n = problem.state_dim(), m = problem.control_dim(), N = problem.horizon;
  const Naming naming = NamingOf(config, n, m);
  const DelayedDynamics& f = *problem.dynamics;
  const std::vector<int>& active = f.active_blocks();
  const auto scratch = f.CreateScratch();
  const CostScratches costs(problem);
  Vector next(n), lambda(n);
  Matrix jacobian(n, f.stacked_dim()), hessian(f.stacked_dim(), f.stacked_dim());
  CostDerivatives cost;
  const auto cost_issue = [&](const WindowView& w, ConstVectorRef u, bool terminal,
                              int i) -> std::string {
    const WindowCost& l = terminal ? *problem.terminal_cost : *problem.stage_cost;
    CostScratch* s = terminal ? costs.terminal.get() : costs.stage.get();
    const double* u_data = terminal ? nullptr : u.data();
    cost.Resize(n, terminal ? 0 : m, problem.num_delays() + 1);
    cost.FitCoupling(n, terminal ? 0 : m, l.coupling());
    if (const double value = l.Value(w, u, s); !std::isfinite(value))
      return fmt::format("{} is {} at {}", CostName(naming, terminal), Text(value),
                         At(naming, i, w, u_data));
    l.Derivatives(w, u, cost, s);
    for (const Matrix* d : {&cost.state_gradient, &cost.state_hessian})
      if (const Eigen::Index e = FirstNonFinite(*d); e >= 0)
        return fmt::format("{}: its {} with respect to {} is {} at {}", CostName(naming, terminal),
                           d == &cost.state_gradient ? "derivative" : "second derivative",
                           naming.states[e % n], Text(d->data()[e]), At(naming, i, w, u_data));
    if (!cost.pair_hessian.allFinite())
      return fmt::format("{}: a second derivative across lags is not finite at {}",
                         CostName(naming, terminal), At(naming, i, w, u_data));
    for (const Matrix* d : {&cost.cross_hessian, &cost.block_cross_hessian, &cost.control_hessian})
      if (!terminal && !d->allFinite())
        return fmt::format(
            "{}: a second derivative with respect to the controls is not finite "
            "at {}",
            CostName(naming, terminal), At(naming, i, w, u_data));
    if (!terminal && !cost.control_gradient.allFinite())
      return fmt::format("{}: its derivative with respect to the controls is not finite at {}",
                         CostName(naming, terminal), At(naming, i, w, u_data));
    return "";
  };
  for (int i = 0; i < N; ++i) {
    const WindowView w = trajectory.window(i);
    const auto u = trajectory.controls.col(i);
    f.Next(w, u, next, scratch.get());
    if (const Eigen::Index r = FirstNonFinite(next); r >= 0)
      return fmt::format("{} is {} at {}", Equation(naming, static_cast<int>(r)), Text(next[r]),
                         At(naming, i, w, u.data()));
    f.Jacobian(w, u, jacobian, scratch.get());
    for (Eigen::Index c = 0; c < jacobian.cols(); ++c)
      for (int r = 0; r < n; ++r)
        if (!std::isfinite(jacobian(r, c)))
          return fmt::format("{}: its derivative with respect to {} is {} at {}",
                             Equation(naming, r), Variable(naming, active, n, static_cast<int>(c)),
                             Text(jacobian(r, c)), At(naming, i, w, u.data()));
    if (const std::string why = cost_issue(w, u, false, i); !why.empty()) return why;
    for (int r = 0; r < n; ++r) {
      lambda.setZero();
      lambda[r] = 1.0;
      f.HessianContraction(w, u, lambda, hessian, scratch.get());
      if (const Eigen::Index e = FirstNonFinite(hessian); e >= 0) {
        const int rows = static_cast<int>(hessian.rows());
        return fmt::format("{}: its second derivative with respect to {} and {} is {} at {}",
                           Equation(naming, r), Variable(naming, active, n, e % rows),
                           Variable(naming, active, n, static_cast<int>(e / rows)),
                           Text(hessian.data()[e]), At(naming, i, w, u.data()));
      }
    }
  }
  return cost_issue(trajectory.window(N), Vector(), true, N);
}

std::string NonFiniteMessage(const std::string& what, const io::ProblemConfig& config,
                             const Problem& problem, const Trajectory& trajectory) {
  const std::string where = DescribeNonFinite(config, problem, trajectory);
  return what + ": no finite policy: " +
         (where.empty() ? "the backward pass overflowed (every value and derivative of the model "
                          "and the cost along the trajectory is finite)"
                        : where);
}

}  // namespace ddpd::commands
