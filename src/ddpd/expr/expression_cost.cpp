// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/expr/expression_cost.hpp"

#include <algorithm>
#include <cctype>
#include <map>
#include <stdexcept>
#include <utility>

namespace ddpd::expr {
namespace {

bool IsNameChar(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }

// The 1-based column of the lag()/delay() call in text that reads target, 0 if none does: each
// call is found by its name and its matching ')' and parsed on its own (a lag's symbol carries
// no column).
int LagColumn(const std::string& text, const NameSpace& names, const Symbol& target) {
  for (size_t at = 0; at < text.size();) {
    if (!IsNameChar(text[at]) || (at > 0 && IsNameChar(text[at - 1]))) {
      ++at;
      continue;
    }
    size_t end = at;
    while (end < text.size() && IsNameChar(text[end])) ++end;
    const std::string word = text.substr(at, end - at);
    size_t open = end;
    while (open < text.size() && std::isspace(static_cast<unsigned char>(text[open]))) ++open;
    if ((word == "lag" || word == "delay") && open < text.size() && text[open] == '(') {
      int depth = 0;
      size_t close = open;
      for (; close < text.size(); ++close) {
        if (text[close] == '(') ++depth;
        if (text[close] == ')' && --depth == 0) break;
      }
      if (close < text.size()) {
        Graph g;
        SymbolTable symbols;
        std::vector<ExpressionIssue> ignored;
        if (ParseExpression(text.substr(at, close + 1 - at), names, g, symbols, {}, ignored) >= 0)
          for (int s = 0; s < symbols.size(); ++s)
            if (symbols[s].kind == target.kind && symbols[s].index == target.index &&
                symbols[s].lag == target.lag)
              return static_cast<int>(at) + 1;
      }
    }
    at = end;
  }
  return 0;
}

NameSpace CostNames(const std::vector<std::string>& states,
                    const std::vector<std::string>& controls,
                    const std::vector<NamedValue>& parameters, double dt, bool terminal) {
  NameSpace names;
  names.states = states;
  names.controls = controls;
  names.parameters = parameters;
  names.controls_allowed = !terminal;
  names.lag_allowed = true;
  names.dt = dt;
  names.context = terminal
                      ? "the terminal cost (it depends on the final state, parameters and t)"
                      : "a cost (it depends on the current state, the control, parameters and t)";
  return names;
}

}  // namespace

CostLags ScanCostLags(const std::vector<std::string>& texts, const std::vector<std::string>& states,
                      const std::vector<std::string>& controls,
                      const std::vector<NamedValue>& parameters, double dt) {
  CostLags lags;
  lags.control_lags.assign(controls.size(), 0);
  const NameSpace names = CostNames(states, controls, parameters, dt, false);
  for (const std::string& text : texts) {
    Graph g;
    SymbolTable symbols;
    std::vector<ExpressionIssue> ignored;
    if (ParseExpression(text, names, g, symbols, {}, ignored) < 0) continue;
    for (int sym = 0; sym < symbols.size(); ++sym) {
      const Symbol& s = symbols[sym];
      if (s.kind == Symbol::Kind::kState) lags.state_window = std::max(lags.state_window, s.lag);
      if (s.kind == Symbol::Kind::kControl && s.lag >= 1 &&
          s.index < static_cast<int>(controls.size())) {
        lags.control_lags[s.index] = std::max(lags.control_lags[s.index], s.lag);
        lags.state_window = std::max(lags.state_window, s.lag - 1);
      }
    }
  }
  return lags;
}

std::shared_ptr<const ExpressionCost> ExpressionCost::Compile(const CostSpec& spec) {
  std::vector<ExpressionIssue> issues;
  CheckNames(spec.states, spec.controls, spec.parameters, issues);
  const Part part = spec.terminal ? Part::kTerminalCost : Part::kStageCost;
  if (spec.num_delays < 0)
    issues.push_back({Part::kModel, -1, "", 0, "a number of delay steps >= 0",
                      std::to_string(spec.num_delays), ""});
  const NameSpace names =
      CostNames(spec.states, spec.controls, spec.parameters, spec.dt, spec.terminal);
  Graph g(spec.compile_budget);
  SymbolTable symbols;
  int root = -1;
  if (issues.empty())
    root =
        ParseExpression(spec.expression, names, g, symbols, {part, -1, "", 0, "", "", ""}, issues);
  if (!issues.empty()) throw ExpressionError(std::move(issues));

  // Time() adds the time symbol if the expression has none: before the tables below are sized.
  const bool uses_time = g.DependsOn({root}, symbols.Time());
  const ControlHistory& history = spec.control_history;
  const int carried = static_cast<int>(history.controls.size());
  const int own = static_cast<int>(spec.states.size());
  const int n = own + carried;
  const int m = spec.terminal ? 0 : static_cast<int>(spec.controls.size());
  const int k = spec.num_delays;

  // Where each symbol is read: (block, index) of the cost's state, or control index (block -1).
  struct Place {
    int block, index;
  };
  std::vector<Place> place(symbols.size(), Place{-2, 0});  // -2: time
  const auto issue = [&](const Symbol& s, std::string expected, std::string found,
                         std::string hint) {
    issues.push_back({part, -1, "", LagColumn(spec.expression, names, s), std::move(expected),
                      std::move(found), std::move(hint)});
  };
  const std::string deepen =
      spec.model_is_expression
          ? ""
          : "a built-in model's window is its own delay; write the model as type ode or discrete "
            "to let a cost read further back";
  for (int sym = 0; sym < symbols.size(); ++sym) {
    const Symbol& s = symbols[sym];
    if (s.kind == Symbol::Kind::kTime) continue;
    if (s.kind == Symbol::Kind::kState) {
      place[sym] = {s.lag, s.index};
      if (s.lag > k)
        issue(s, "a lag of at most " + std::to_string(k) + " steps (the model's window)",
              "lag " + std::to_string(s.lag) + " of the state '" + spec.states[s.index] + "'",
              deepen);
    } else if (s.kind == Symbol::Kind::kControl && s.lag == 0) {
      place[sym] = {-1, s.index};
    } else if (s.kind == Symbol::Kind::kControl) {
      const auto h = std::find(history.controls.begin(), history.controls.end(), s.index);
      const std::string what =
          "lag " + std::to_string(s.lag) + " of the control '" + spec.controls[s.index] + "'";
      if (h == history.controls.end()) {
        issue(s,
              spec.model_is_expression ? "a past control the model carries"
                                       : "a state (a built-in model carries no past controls)",
              what,
              spec.model_is_expression
                  ? ""
                  : "write the model as type ode or discrete to penalise past controls");
        continue;
      }
      place[sym] = {s.lag - 1,
                    history.model_states + static_cast<int>(h - history.controls.begin())};
      if (s.lag - 1 > k)
        issue(s, "a lag of at most " + std::to_string(k + 1) + " steps (the model's window)", what,
              "");
    } else {
      issue(s, "states, controls, parameters, t and pi", "a term a cost cannot evaluate", "");
    }
  }
  if (!issues.empty()) throw ExpressionError(std::move(issues));

  auto cost = std::shared_ptr<ExpressionCost>(new ExpressionCost());
  cost->n_ = n;
  cost->m_ = m;
  cost->k_ = k;
  cost->terminal_ = spec.terminal;
  cost->uses_time_ = uses_time;

  // z = (x^0, u, then the other blocks' entries read, by block and index): the symbol of each
  // entry (-1: the cost cannot depend on it). Without lags z is (x^0, u) alone, and the graph
  // is built in the same order as for a cost that cannot have lags.
  std::vector<int> z(n + m, -1);
  std::vector<Place> extra;  // of z[n + m + e]
  std::vector<std::pair<Place, int>> lagged;
  int deepest = 0;
  for (int sym = 0; sym < symbols.size(); ++sym) {
    const Place p = place[sym];
    if (p.block == 0) z[p.index] = sym;
    if (p.block == -1 && p.index < m) z[n + p.index] = sym;
    if (p.block >= 1) lagged.push_back({p, sym});
    deepest = std::max(deepest, p.block);
  }
  std::sort(lagged.begin(), lagged.end(), [](const auto& a, const auto& b) {
    return std::make_pair(a.first.block, a.first.index) <
           std::make_pair(b.first.block, b.first.index);
  });
  for (const auto& [p, sym] : lagged) {
    z.push_back(sym);
    extra.push_back(p);
  }
  const int size = static_cast<int>(z.size());
  const auto block_of = [&](int c) { return c < n ? 0 : c < n + m ? -1 : extra[c - n - m].block; };
  const auto index_of = [&](int c) {
    return c < n ? c : c < n + m ? c - n : extra[c - n - m].index;
  };

  std::vector<int> gradient(size, g.zero());
  for (int c = 0; c < size; ++c)
    if (z[c] >= 0) gradient[c] = g.Derivative({root}, z[c])[0];
  std::vector<int> outputs;
  std::vector<std::pair<int, int>> entries;  // per output: (c, d), d = -1 for a gradient entry
  for (int c = 0; c < size; ++c)
    if (gradient[c] != g.zero()) {
      entries.push_back({c, -1});
      outputs.push_back(gradient[c]);
    }
  for (int d = 0; d < size; ++d) {
    if (z[d] < 0) continue;
    const std::vector<int> column = g.Derivative(gradient, z[d]);
    for (int c = 0; c <= d; ++c)
      if (column[c] != g.zero()) {
        entries.push_back({c, d});
        outputs.push_back(column[c]);
      }
  }
  for (const auto& [c, d] : entries) {
    if (d >= 0) continue;
    const int b = block_of(c);
    if (b == -1)
      cost->reads_controls_ = true;
    else if (std::find(cost->gradient_blocks_.begin(), cost->gradient_blocks_.end(), b) ==
             cost->gradient_blocks_.end())
      cost->gradient_blocks_.push_back(b);
  }
  std::sort(cost->gradient_blocks_.begin(), cost->gradient_blocks_.end());
  cost->value_ = Program(g, {root}, symbols.size());
  cost->derivatives_ = Program(g, outputs, symbols.size());

  // The blocks the Hessian couples: pairs of state blocks (j < l) and blocks j >= 1 with u.
  std::map<std::pair<int, int>, int> pair_index;
  std::map<int, int> control_block_index;
  for (const auto& [c, d] : entries) {
    if (d < 0) continue;
    const int bc = block_of(c), bd = block_of(d);
    if (bc >= 0 && bd >= 0 && bc != bd) pair_index[{std::min(bc, bd), std::max(bc, bd)}] = 0;
    if ((bc == -1 && bd >= 1) || (bd == -1 && bc >= 1)) control_block_index[std::max(bc, bd)] = 0;
  }
  for (auto& [pair, p] : pair_index) {
    p = static_cast<int>(cost->coupling_.state_pairs.size());
    cost->coupling_.state_pairs.push_back(pair);
  }
  for (auto& [block, q] : control_block_index) {
    q = static_cast<int>(cost->coupling_.control_blocks.size());
    cost->coupling_.control_blocks.push_back(block);
  }
  cost->hessian_blocks_.assign(deepest + 1, 0);
  for (size_t o = 0; o < entries.size(); ++o) {
    const int reg = cost->derivatives_.output_register(static_cast<int>(o));
    const auto [c, d] = entries[o];
    if (c < n + m && d < n + m) {  // within (x^0, u): the separable cost's stores
      cost->stores_.push_back({reg, c, d});
      if (d >= 0 && d < n) cost->hessian_blocks_[0] = 1;
      continue;
    }
    const int bc = block_of(c), ic = index_of(c);
    if (d < 0) {
      cost->lag_stores_.push_back({reg, LagTarget::kStateGradient, ic, bc, -1, -1});
      continue;
    }
    const int bd = block_of(d), id = index_of(d);  // bd >= 1: d is past (x^0, u)
    if (bc == bd) {
      cost->hessian_blocks_[bd] = 1;
      cost->lag_stores_.push_back(
          {reg, LagTarget::kStateHessian, ic, bd * n + id, id, bd * n + ic});
    } else if (bc == -1) {
      const int q = control_block_index.at(bd);
      cost->lag_stores_.push_back({reg, LagTarget::kBlockCrossHessian, id, q * m + ic, -1, -1});
    } else {  // bc < bd: c is in block 0 or an earlier block than d
      const int p = pair_index.at({bc, bd});
      cost->lag_stores_.push_back({reg, LagTarget::kPairHessian, ic, p * n + id, -1, -1});
    }
  }
  const auto loads_of = [&](const Program& program) {
    std::vector<ExpressionCost::Load> loads;
    for (int sym = 0; sym < symbols.size(); ++sym) {
      const int reg = program.input_register(sym);
      if (reg < 0) continue;
      const Place p = place[sym];
      loads.push_back({reg, p.index, p.block == -1, p.block == -2, std::max(p.block, 0)});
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
  for (const Load& l : loads)
    regs[l.reg] = l.time      ? t
                  : l.control ? u[l.index]
                  : l.block   ? w.block(l.block)[l.index]
                              : x[l.index];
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
  if (lag_stores_.empty()) return;
  out.FitCoupling(n, m_, coupling_);  // sized already by every caller that does not allocate
  out.pair_hessian.setZero();
  out.block_cross_hessian.setZero();
  for (const LagStore& s : lag_stores_) {
    Matrix& target = s.target == LagTarget::kStateGradient  ? out.state_gradient
                     : s.target == LagTarget::kStateHessian ? out.state_hessian
                     : s.target == LagTarget::kPairHessian  ? out.pair_hessian
                                                            : out.block_cross_hessian;
    const double v = regs[s.reg];
    target(s.row, s.col) = v;
    if (s.mirror_row >= 0) target(s.mirror_row, s.mirror_col) = v;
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
