// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/expr/expression_cost.hpp"

#include <stdexcept>

namespace ddpd::expr {

std::shared_ptr<const ExpressionCost> ExpressionCost::Compile(const CostSpec& spec) {
  std::vector<ExpressionIssue> issues;
  CheckNames(spec.states, spec.controls, spec.parameters, issues);
  const Part part = spec.terminal ? Part::kTerminalCost : Part::kStageCost;
  if (spec.num_delays < 0)
    issues.push_back({Part::kModel, -1, "", 0, "a number of delay steps >= 0",
                      std::to_string(spec.num_delays), ""});
  NameSpace names;
  names.states = spec.states;
  names.controls = spec.controls;
  names.parameters = spec.parameters;
  names.controls_allowed = !spec.terminal;
  names.lag_allowed = false;
  names.context = spec.terminal
                      ? "the terminal cost (it depends on the final state, parameters and t)"
                      : "a cost (it depends on the current state, the control, parameters and t)";
  Graph g(spec.compile_budget);
  SymbolTable symbols;
  int root = -1;
  if (issues.empty())
    root =
        ParseExpression(spec.expression, names, g, symbols, {part, -1, "", 0, "", "", ""}, issues);
  if (!issues.empty()) throw ExpressionError(std::move(issues));

  auto cost = std::shared_ptr<ExpressionCost>(new ExpressionCost());
  const int n = static_cast<int>(spec.states.size());
  const int m = spec.terminal ? 0 : static_cast<int>(spec.controls.size());
  cost->n_ = n;
  cost->m_ = m;
  cost->k_ = spec.num_delays;
  cost->terminal_ = spec.terminal;
  cost->uses_time_ = g.DependsOn({root}, symbols.Time());

  // z = (x^0, u): the symbol of each entry (-1: the cost cannot depend on it).
  std::vector<int> z(n + m, -1);
  for (int sym = 0; sym < symbols.size(); ++sym) {
    const Symbol& s = symbols[sym];
    if (s.kind == Symbol::Kind::kState) z[s.index] = sym;
    if (s.kind == Symbol::Kind::kControl && s.index < m) z[n + s.index] = sym;
  }
  std::vector<int> gradient(n + m, g.zero());
  for (int c = 0; c < n + m; ++c)
    if (z[c] >= 0) gradient[c] = g.Derivative({root}, z[c])[0];
  std::vector<int> outputs;
  for (int c = 0; c < n + m; ++c)
    if (gradient[c] != g.zero()) {
      cost->stores_.push_back({-1, c, -1});
      outputs.push_back(gradient[c]);
    }
  for (int d = 0; d < n + m; ++d) {
    if (z[d] < 0) continue;
    const std::vector<int> column = g.Derivative(gradient, z[d]);
    for (int c = 0; c <= d; ++c)
      if (column[c] != g.zero()) {
        cost->stores_.push_back({-1, c, d});
        outputs.push_back(column[c]);
        if (d < n) cost->has_state_hessian_ = true;
      }
  }
  cost->value_ = Program(g, {root}, symbols.size());
  cost->derivatives_ = Program(g, outputs, symbols.size());
  for (size_t o = 0; o < outputs.size(); ++o)
    cost->stores_[o].reg = cost->derivatives_.output_register(static_cast<int>(o));
  const auto loads_of = [&](const Program& program) {
    std::vector<ExpressionCost::Load> loads;
    for (int sym = 0; sym < symbols.size(); ++sym) {
      const int reg = program.input_register(sym);
      if (reg < 0) continue;
      const Symbol& s = symbols[sym];
      loads.push_back(
          {reg, s.index, s.kind == Symbol::Kind::kControl, s.kind == Symbol::Kind::kTime});
    }
    return loads;
  };
  cost->value_loads_ = loads_of(cost->value_);
  cost->derivative_loads_ = loads_of(cost->derivatives_);
  return cost;
}

struct ExpressionCost::Scratch final : CostScratch {
  explicit Scratch(const ExpressionCost& cost)
      : value(cost.value_.NewRegisters()), derivatives(cost.derivatives_.NewRegisters()) {}
  std::vector<double> value, derivatives;
};

std::unique_ptr<CostScratch> ExpressionCost::CreateScratch() const {
  return std::make_unique<Scratch>(*this);
}

void ExpressionCost::LoadInputs(const std::vector<Load>& loads, const WindowView& w,
                                ConstVectorRef u, double t, double* regs) const {
  const double* x = w.block(0).data();
  for (const Load& l : loads) regs[l.reg] = l.time ? t : l.control ? u[l.index] : x[l.index];
}

double ExpressionCost::Value(const WindowView& w, ConstVectorRef u, CostScratch* scratch) const {
  return ValueAt(w, u, w.time(), scratch);
}

void ExpressionCost::Derivatives(const WindowView& w, ConstVectorRef u, CostDerivatives& out,
                                 CostScratch* scratch) const {
  DerivativesAt(w, u, w.time(), out, scratch);
}

double ExpressionCost::ValueAt(const WindowView& w, ConstVectorRef u, double t,
                               CostScratch* scratch) const {
  std::unique_ptr<CostScratch> temporary = scratch ? nullptr : CreateScratch();
  double* regs = static_cast<Scratch*>(scratch ? scratch : temporary.get())->value.data();
  LoadInputs(value_loads_, w, u, t, regs);
  value_.Run(regs);
  return regs[value_.output_register(0)];
}

void ExpressionCost::DerivativesAt(const WindowView& w, ConstVectorRef u, double t,
                                   CostDerivatives& out, CostScratch* scratch) const {
  std::unique_ptr<CostScratch> temporary = scratch ? nullptr : CreateScratch();
  double* regs = static_cast<Scratch*>(scratch ? scratch : temporary.get())->derivatives.data();
  LoadInputs(derivative_loads_, w, u, t, regs);
  derivatives_.Run(regs);
  out.state_gradient.setZero();
  out.control_gradient.setZero();
  out.state_hessian.setZero();
  out.cross_hessian.setZero();
  out.control_hessian.setZero();
  const int n = n_;
  for (const Store& s : stores_) {
    const double v = regs[s.reg];
    if (s.col < 0) {
      if (s.row < n)
        out.state_gradient(s.row, 0) = v;
      else
        out.control_gradient[s.row - n] = v;
    } else if (s.col < n) {  // both in x (row <= col)
      out.state_hessian(s.row, s.col) = out.state_hessian(s.col, s.row) = v;
    } else if (s.row < n) {
      out.cross_hessian(s.row, s.col - n) = v;
    } else {
      out.control_hessian(s.row - n, s.col - n) = out.control_hessian(s.col - n, s.row - n) = v;
    }
  }
}

std::shared_ptr<const ExpressionCost> CompileCost(const CostSpec& spec) {
  try {
    return ExpressionCost::Compile(spec);
  } catch (const GraphTooLarge& e) {
    throw ExpressionError(
        {{spec.terminal ? Part::kTerminalCost : Part::kStageCost, -1, "", 0,
          "a cost whose expression and its first and second derivatives take at most " +
              std::to_string(e.budget) + " operations to build",
          "more (split the expressions or use fewer delayed states)", ""}});
  }
}

}  // namespace ddpd::expr
