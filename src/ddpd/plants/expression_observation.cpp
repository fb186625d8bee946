// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/plants/expression_observation.hpp"

#include <stdexcept>

#include "ddpd/expr/expression_error.hpp"
#include "ddpd/expr/parser.hpp"

namespace ddpd {

ExpressionObservation::ExpressionObservation(std::vector<std::string> state_names,
                                             std::vector<std::string> expressions,
                                             const Vector& rest_state)
    : state_names_(std::move(state_names)), expressions_(std::move(expressions)) {
  using namespace expr;
  std::vector<ExpressionIssue> issues;
  CheckNames(state_names_, {}, {}, issues);
  if (expressions_.empty())
    issues.push_back({Part::kEquation, -1, "", 0, "at least one expression", "none", ""});
  NameSpace names;
  names.states = state_names_;
  names.controls_allowed = false;
  names.lag_allowed = false;
  names.context = "an observation (it depends on the plant's current state only)";
  Graph g;
  SymbolTable symbols;
  std::vector<int> roots;
  if (issues.empty())
    for (int i = 0; i < static_cast<int>(expressions_.size()); ++i)
      roots.push_back(ParseExpression(expressions_[i], names, g, symbols,
                                      {Part::kEquation, i, "", 0, "", "", ""}, issues));
  if (!issues.empty()) throw ExpressionError(std::move(issues));
  for (int sym = 0; sym < symbols.size(); ++sym)
    if (symbols[sym].kind == Symbol::Kind::kTime)
      throw ExpressionError(
          {{Part::kEquation, -1, "", 0, "an expression of the plant's state", "t", ""}});
  const int n = static_cast<int>(state_names_.size());
  std::vector<int> outputs;
  for (int sym = 0; sym < symbols.size(); ++sym) {
    if (symbols[sym].kind != Symbol::Kind::kState) continue;
    const std::vector<int> column = g.Derivative(roots, sym);
    for (int r = 0; r < static_cast<int>(roots.size()); ++r)
      if (column[r] != g.zero()) {
        jacobian_stores_.push_back({-1, r, symbols[sym].index});
        outputs.push_back(column[r]);
      }
  }
  value_ = Program(g, roots, symbols.size());
  jacobian_ = Program(g, outputs, symbols.size());
  for (size_t o = 0; o < outputs.size(); ++o)
    jacobian_stores_[o].reg = jacobian_.output_register(static_cast<int>(o));
  for (int sym = 0; sym < symbols.size(); ++sym) {
    if (symbols[sym].kind != Symbol::Kind::kState) continue;
    if (const int reg = value_.input_register(sym); reg >= 0)
      value_loads_.push_back({reg, symbols[sym].index});
    if (const int reg = jacobian_.input_register(sym); reg >= 0)
      jacobian_loads_.push_back({reg, symbols[sym].index});
  }
  if (rest_state.size() != n)
    throw std::invalid_argument("ExpressionObservation: the rest state has the wrong size");
  rest_ = Vector(dim());
  Map(rest_state, rest_, nullptr);
  if (!rest_.allFinite())
    throw std::invalid_argument("the observation of the plant's rest state is not finite");
}

struct ExpressionObservation::Scratch final : ObservationScratch {
  explicit Scratch(const ExpressionObservation& h)
      : value(h.value_.NewRegisters()), jacobian(h.jacobian_.NewRegisters()) {}
  std::vector<double> value, jacobian;
};

std::unique_ptr<ObservationScratch> ExpressionObservation::CreateScratch() const {
  return std::make_unique<Scratch>(*this);
}

void ExpressionObservation::Run(const expr::Program& program, const std::vector<Load>& loads,
                                ConstVectorRef x, double* regs) const {
  for (const Load& l : loads) regs[l.reg] = x[l.state];
  program.Run(regs);
}

void ExpressionObservation::Map(ConstVectorRef x, VectorRef y, ObservationScratch* scratch) const {
  std::unique_ptr<ObservationScratch> temporary = scratch ? nullptr : CreateScratch();
  double* regs = static_cast<Scratch*>(scratch ? scratch : temporary.get())->value.data();
  Run(value_, value_loads_, x, regs);
  for (int r = 0; r < dim(); ++r) y[r] = regs[value_.output_register(r)];
}

void ExpressionObservation::Jacobian(ConstVectorRef x, MatrixRef jacobian,
                                     ObservationScratch* scratch) const {
  std::unique_ptr<ObservationScratch> temporary = scratch ? nullptr : CreateScratch();
  double* regs = static_cast<Scratch*>(scratch ? scratch : temporary.get())->jacobian.data();
  Run(jacobian_, jacobian_loads_, x, regs);
  jacobian.setZero();
  for (const Store& s : jacobian_stores_) jacobian(s.row, s.col) = regs[s.reg];
}

}  // namespace ddpd
