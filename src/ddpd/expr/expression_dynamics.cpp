// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/expr/expression_dynamics.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>

#include "ddpd/core/delay_steps.hpp"
#include "ddpd/expr/implicit_dynamics.hpp"

namespace ddpd::expr {

struct ExpressionDynamics::Scratch final : ModelScratch {
  explicit Scratch(const ExpressionDynamics& model)
      : next(model.next_.program.NewRegisters()),
        jacobian(model.jacobian_.program.NewRegisters()),
        hessian(model.hessian_.program.NewRegisters()),
        delays(model.delays_.program.NewRegisters()) {}
  std::vector<double> next, jacobian, hessian, delays;
};

namespace {

std::string Fmt(double v) {
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.12g", v);
  return buffer;
}

// The discrete map f (one node per state) over grid symbols, from the parsed right-hand sides.
std::vector<int> DiscreteMap(const ModelSpec& spec, Graph& g, SymbolTable& symbols,
                             const std::vector<int>& rhs) {
  const int n = static_cast<int>(spec.states.size());
  if (spec.kind == ModelSpec::Kind::kDiscrete) return rhs;
  const int dt = g.Constant(spec.dt);
  std::vector<int> x(n);
  for (int s = 0; s < n; ++s) x[s] = g.Variable(symbols.State(s, 0));
  if (spec.method == ModelSpec::Method::kEuler) {
    std::vector<int> f(n);
    for (int s = 0; s < n; ++s) f[s] = g.Add(x[s], g.Mul(dt, rhs[s]));
    return f;
  }
  // RK4. Replacements by symbol for each stage (see the header for the stage values).
  const int num_symbols = symbols.size();  // the parsed symbols; new ones below are grid only
  const int half = g.Constant(0.5), half_dt = g.Constant(0.5 * spec.dt);
  const int time = symbols.Time();
  const int t = g.Variable(time);
  const auto stage = [&](const std::vector<int>& k, int step, double theta) {
    std::vector<int> replacement(std::max(num_symbols, time + 1), -1);
    for (int sym = 0; sym < num_symbols; ++sym) {
      const Symbol s = symbols[sym];
      if (s.kind != Symbol::Kind::kState) continue;
      if (s.lag == 0) {
        if (!k.empty()) replacement[sym] = g.Add(x[s.index], g.Mul(step, k[s.index]));
      } else if (theta == 0.5) {
        const int older = g.Variable(symbols.State(s.index, s.lag));
        const int newer = g.Variable(symbols.State(s.index, s.lag - 1));
        replacement[sym] = g.Mul(half, g.Add(older, newer));
      } else if (theta == 1.0) {
        replacement[sym] = g.Variable(symbols.State(s.index, s.lag - 1));
      }
    }
    if (theta > 0) replacement[time] = g.Add(t, g.Constant(theta * spec.dt));
    return g.Substitute(rhs, replacement);
  };
  const std::vector<int> k1 = rhs;
  const std::vector<int> k2 = stage(k1, half_dt, 0.5);
  const std::vector<int> k3 = stage(k2, half_dt, 0.5);
  const std::vector<int> k4 = stage(k3, dt, 1.0);
  const int sixth = g.Constant(spec.dt / 6.0), two = g.Constant(2.0);
  std::vector<int> f(n);
  for (int s = 0; s < n; ++s) {
    const int sum = g.Add(g.Add(g.Add(k1[s], g.Mul(two, k2[s])), g.Mul(two, k3[s])), k4[s]);
    f[s] = g.Add(x[s], g.Mul(sixth, sum));
  }
  return f;
}

// Input delays: every past control u_{i-l}[c] (l >= 1) that f reads becomes the carried state
// p_h at lag l - 1 (state n + h), and f gets the rows p_h next = u_i[c]. Controls are carried
// in ascending order, each to the longest lag f reads or the spec asks for.
ControlHistory CarryPastControls(const ModelSpec& spec, Graph& g, SymbolTable& symbols,
                                 std::vector<int>& f, std::vector<int>& also) {
  const int n = static_cast<int>(spec.states.size());
  const int m = static_cast<int>(spec.controls.size());
  std::vector<int> longest(m, 0);
  const std::vector<char> reach = g.Reachable(f);
  for (int id = 0; id < g.size(); ++id) {
    if (!reach[id] || g.node(id).op != Op::kVar) continue;
    const Symbol& s = symbols[g.node(id).a];
    if (s.kind == Symbol::Kind::kControl) longest[s.index] = std::max(longest[s.index], s.lag);
  }
  for (int c = 0; c < m && c < static_cast<int>(spec.control_history_lags.size()); ++c)
    longest[c] = std::max(longest[c], spec.control_history_lags[c]);
  ControlHistory history;
  history.model_states = n;
  std::vector<int> carried(m, -1);
  for (int c = 0; c < m; ++c)
    if (longest[c] > 0) {
      carried[c] = static_cast<int>(history.controls.size());
      history.controls.push_back(c);
      history.longest_lag.push_back(longest[c]);
    }
  if (history.controls.empty()) return history;
  const int parsed = symbols.size();
  std::vector<int> replacement(parsed, -1);
  for (int sym = 0; sym < parsed; ++sym) {
    const Symbol s = symbols[sym];  // a copy: State() below may grow the table
    if (s.kind == Symbol::Kind::kControl && s.lag >= 1)
      replacement[sym] = g.Variable(symbols.State(n + carried[s.index], s.lag - 1));
  }
  f = g.Substitute(f, replacement);
  also = g.Substitute(also, replacement);
  for (int c : history.controls) f.push_back(g.Variable(symbols.Control(c, 0)));
  return history;
}

}  // namespace

std::shared_ptr<const ExpressionDynamics> ExpressionDynamics::Compile(const ModelSpec& spec) {
  std::vector<ExpressionIssue> issues;
  CheckNames(spec.states, spec.controls, spec.parameters, issues);
  const bool ode = spec.kind == ModelSpec::Kind::kOde;
  if (ode && !(spec.dt > 0 && std::isfinite(spec.dt)))
    issues.push_back(
        {Part::kModel, -1, "dt", 0, "a time step dt > 0 for an ode model", Fmt(spec.dt), ""});
  const int n = static_cast<int>(spec.states.size());
  const int m = static_cast<int>(spec.controls.size());

  Graph g(spec.compile_budget);
  SymbolTable symbols;
  NameSpace names;
  names.states = spec.states;
  names.controls = spec.controls;
  names.parameters = spec.parameters;
  names.dt = ode && spec.dt > 0 && std::isfinite(spec.dt) ? spec.dt : 0;
  names.cubic = spec.delay_interpolation == ModelSpec::Interpolation::kCubic;
  const char* const delay_unit = ode ? " (seconds)" : " (steps)";
  if (!(spec.max_delay >= 0) || !std::isfinite(spec.max_delay)) {
    issues.push_back({Part::kModel, -1, "max_delay", 0,
                      std::string("a finite max_delay >= 0") + delay_unit, Fmt(spec.max_delay),
                      ""});
    names.max_delay_steps = -1;
  } else if (spec.max_delay > 0 && (!ode || names.dt > 0)) {
    // The window holds every slot a delay up to max_delay reads: L = ceil(max_delay / dt).
    const double steps = ode ? spec.max_delay / names.dt : spec.max_delay;
    const std::optional<double> whole = WholeDelaySteps(steps);
    const double L = std::max(1.0, whole ? *whole : std::ceil(steps));
    if (L > kMaxLag)
      issues.push_back({Part::kModel, -1, "max_delay", 0,
                        "a max_delay of at most " + std::to_string(kMaxLag) + " steps",
                        Fmt(spec.max_delay) + " = " + Fmt(steps) + " steps", ""});
    names.max_delay_steps = L > kMaxLag ? -1 : static_cast<int>(L);
  }
  std::vector<VaryingDelay> varying;
  std::vector<int> varying_equation;  // the equation of each varying delay
  std::vector<int> rhs(n, -1);
  std::vector<int> defined_by(n, -1);
  for (size_t e = 0; e < spec.equations.size(); ++e) {
    const Equation& eq = spec.equations[e];
    const ExpressionIssue where{Part::kEquation, static_cast<int>(e), eq.state, 0, "", "", ""};
    const NameSpace::Declared declared = names.Find(eq.state);
    if (declared.kind != NameSpace::Declared::Kind::kState) {
      ExpressionIssue issue = where;
      issue.expected = "an equation for a declared state";
      issue.found = "the unknown state '" + eq.state + "'";
      const std::string close = names.TakeHint() ? ClosestName(eq.state, spec.states) : "";
      if (!close.empty()) issue.hint = "did you mean '" + close + "'?";
      issues.push_back(issue);
      continue;
    }
    const int s = declared.index;
    if (defined_by[s] >= 0) {
      ExpressionIssue issue = where;
      issue.expected = "one equation per state";
      issue.found = "a second equation for '" + eq.state + "' (the first is equation " +
                    std::to_string(defined_by[s]) + ")";
      issues.push_back(issue);
      continue;
    }
    defined_by[s] = static_cast<int>(e);
    rhs[s] = ParseExpression(eq.text, names, g, symbols, where, issues, &varying);
    varying_equation.resize(varying.size(), static_cast<int>(e));
  }
  for (int s = 0; s < n; ++s)
    if (defined_by[s] < 0)
      issues.push_back(
          {Part::kStateName, s, spec.states[s], 0,
           std::string("an equation for every state (") + (ode ? "dx/dt" : "x_{i+1}") + ")",
           "none for '" + spec.states[s] + "'", ""});
  if (!issues.empty()) throw ExpressionError(std::move(issues));

  if (ode && (spec.method == ModelSpec::Method::kImplicitEuler ||
              spec.method == ModelSpec::Method::kTrapezoidal)) {
    auto model = std::shared_ptr<ExpressionDynamics>(new ExpressionDynamics());
    model->implicit_ = ImplicitDynamics::Compile(spec, g, symbols, rhs);
    model->n_ = n;
    model->m_ = m;
    model->k_ = model->implicit_->num_delays();
    model->active_ = model->implicit_->active_blocks();
    model->uses_time_ = model->implicit_->uses_time();
    return model;
  }
  std::vector<int> f = DiscreteMap(spec, g, symbols, rhs);
  // The raw delays in steps at the grid point t_i (the first stage for rk4), for counting
  // where they are clamped.
  std::vector<int> raw_delays;
  for (const VaryingDelay& d : varying) raw_delays.push_back(d.steps);
  ControlHistory history = CarryPastControls(spec, g, symbols, f, raw_delays);
  const int N = n + static_cast<int>(history.controls.size());  // with the carried controls

  auto model = std::shared_ptr<ExpressionDynamics>(new ExpressionDynamics());
  model->n_ = N;
  model->m_ = m;
  if (ode && spec.method == ModelSpec::Method::kEuler) model->euler_dt_ = spec.dt;
  // Active blocks: the lags of the state symbols f depends on.
  const std::vector<char> reach = g.Reachable(f);
  std::vector<int> lags;
  for (int id = 0; id < g.size(); ++id) {
    if (!reach[id] || g.node(id).op != Op::kVar) continue;
    const Symbol& s = symbols[g.node(id).a];
    if (s.kind == Symbol::Kind::kState) lags.push_back(s.lag);
    if (s.kind == Symbol::Kind::kTime) model->uses_time_ = true;
  }
  if (lags.empty()) lags.push_back(0);
  std::sort(lags.begin(), lags.end());
  lags.erase(std::unique(lags.begin(), lags.end()), lags.end());
  model->active_ = lags;
  model->k_ = std::max(lags.back(), spec.min_window);
  // u_{i-l} is p at lag l - 1: the window must hold the longest carried lag.
  for (int l : history.longest_lag) model->k_ = std::max(model->k_, l - 1);
  if (!history.controls.empty()) model->history_ = std::make_unique<ControlHistory>(history);

  // The stacked variable z: (state s, active position a) at a n + s, control c at A n + c.
  const int A = static_cast<int>(lags.size());
  std::vector<int> z_symbol(A * N + m, -1);  // -1: f cannot depend on it
  for (int sym = 0; sym < symbols.size(); ++sym) {
    const Symbol& s = symbols[sym];
    if (s.kind == Symbol::Kind::kState) {
      const auto pos = std::lower_bound(lags.begin(), lags.end(), s.lag);
      if (pos != lags.end() && *pos == s.lag) z_symbol[(pos - lags.begin()) * N + s.index] = sym;
    } else if (s.kind == Symbol::Kind::kControl && s.lag == 0) {  // past ones are now states
      z_symbol[A * N + s.index] = sym;
    }
  }
  // The z symbols that exist and their columns (the others cannot enter f). Every table below
  // is sparse, (row, column, node) for the derivatives that are not zero: a model of 10^5
  // controls that f does not read needs no 10^5 x 10^5 table.
  std::vector<int> used, used_column;
  for (size_t c = 0; c < z_symbol.size(); ++c)
    if (z_symbol[c] >= 0) {
      used.push_back(z_symbol[c]);
      used_column.push_back(static_cast<int>(c));
    }
  struct Entry {
    int row, col, node;
  };
  const auto nodes_of = [](const std::vector<Entry>& entries) {
    std::vector<int> nodes;
    nodes.reserve(entries.size());
    for (const Entry& e : entries) nodes.push_back(e.node);
    return nodes;
  };
  // First derivatives: forward sweeps (one per z variable) or reverse sweeps (one per state),
  // whichever compiles to fewer instructions (reverse wins for rk4's nested stages). Both
  // list the entries by column, then row.
  std::vector<Entry> jac;
  {
    std::vector<Entry> forward, reverse;
    const auto by_symbol = g.SparseDerivatives(f, used);
    for (size_t u = 0; u < used.size(); ++u)
      for (const auto& [row, node] : by_symbol[u]) forward.push_back({row, used_column[u], node});
    for (int p = 0; p < N; ++p) {
      const std::vector<int> row = g.Gradient({f[p]}, {g.one()}, used);
      for (size_t u = 0; u < used.size(); ++u)
        if (row[u] != g.zero()) reverse.push_back({p, used_column[u], row[u]});
    }
    std::stable_sort(reverse.begin(), reverse.end(),
                     [](const Entry& a, const Entry& b) { return a.col < b.col; });
    const auto instructions = [&](const std::vector<Entry>& entries) {
      return Program(g, nodes_of(entries), symbols.size()).num_instructions();
    };
    jac = instructions(reverse) < instructions(forward) ? std::move(reverse) : std::move(forward);
  }
  // lambda . f_zz: G = f_z^T lambda by reverse mode (one sweep, the size of f's DAG), then
  // H(c, d) = dG_c/dz_d for c <= d by forward sweeps (forward over reverse), by d, then c.
  std::vector<int> lambda(N);
  for (int p = 0; p < N; ++p) lambda[p] = g.Variable(symbols.Auxiliary(p));
  const std::vector<int> gradient = g.Gradient(f, lambda, used);
  std::vector<Entry> hess;  // row c <= column d
  {
    const auto by_symbol = g.SparseDerivatives(gradient, used);
    for (size_t u = 0; u < used.size(); ++u)
      for (const auto& [c, node] : by_symbol[u])
        if (used_column[c] <= used_column[u])
          hess.push_back({used_column[c], used_column[u], node});
  }

  // Programs and their loads and stores.
  const auto loads_of = [&](const Program& program) {
    std::vector<ExpressionDynamics::Input> loads;
    for (int sym = 0; sym < symbols.size(); ++sym) {
      const int reg = program.input_register(sym);
      if (reg < 0) continue;
      const Symbol& s = symbols[sym];
      using Source = ExpressionDynamics::Input::Source;
      switch (s.kind) {
        case Symbol::Kind::kState:
          loads.push_back({Source::kState, reg, s.index, s.lag});
          break;
        case Symbol::Kind::kControl:
          loads.push_back({Source::kControl, reg, s.index, 0});
          break;
        case Symbol::Kind::kTime:
          loads.push_back({Source::kTime, reg, 0, 0});
          break;
        case Symbol::Kind::kAuxiliary:
          loads.push_back({Source::kLambda, reg, s.index, 0});
          break;
      }
    }
    return loads;
  };
  const auto compile = [&](const std::vector<int>& outputs,
                           const std::vector<std::pair<int, int>>& where) {
    ExpressionDynamics::Compiled c;
    c.program = Program(g, outputs, symbols.size());
    c.loads = loads_of(c.program);
    for (size_t o = 0; o < outputs.size(); ++o)
      c.stores.push_back(
          {c.program.output_register(static_cast<int>(o)), where[o].first, where[o].second});
    return c;
  };
  {
    std::vector<std::pair<int, int>> where;
    for (int p = 0; p < N; ++p) where.emplace_back(p, 0);
    model->next_ = compile(f, where);
  }
  const auto compile_entries = [&](const std::vector<Entry>& entries) {
    std::vector<std::pair<int, int>> where;
    where.reserve(entries.size());
    for (const Entry& e : entries) where.emplace_back(e.row, e.col);
    return compile(nodes_of(entries), where);
  };
  model->jacobian_ = compile_entries(jac);
  model->hessian_ = compile_entries(hess);
  if (!raw_delays.empty()) {
    std::vector<std::pair<int, int>> where;
    for (size_t d = 0; d < raw_delays.size(); ++d) {
      where.emplace_back(static_cast<int>(d), 0);
      model->varying_.push_back(varying[d].text + " in the equation of " +
                                spec.equations[varying_equation[d]].state);
    }
    model->delays_ = compile(raw_delays, where);
    model->max_delay_steps_ = names.max_delay_steps;
  }
  return model;
}

std::unique_ptr<ModelScratch> ExpressionDynamics::CreateScratch() const {
  if (implicit_) return implicit_->CreateScratch();
  return std::make_unique<Scratch>(*this);
}

ExpressionDynamics::Scratch& ExpressionDynamics::ScratchOf(
    ModelScratch* scratch, std::unique_ptr<ModelScratch>& temporary) const {
  if (!scratch) scratch = (temporary = CreateScratch()).get();
  return *static_cast<Scratch*>(scratch);
}

void ExpressionDynamics::LoadInputs(const Compiled& c, const WindowView& w, ConstVectorRef u,
                                    double t, const double* lambda, double* regs) const {
  const double* newest = w.block(0).data();
  for (const auto& l : c.loads) {
    switch (l.source) {
      case Input::Source::kState:
        regs[l.reg] = newest[l.index - static_cast<long>(l.lag) * n_];
        break;
      case Input::Source::kControl:
        regs[l.reg] = u[l.index];
        break;
      case Input::Source::kTime:
        regs[l.reg] = t;
        break;
      case Input::Source::kLambda:
        regs[l.reg] = lambda[l.index];
        break;
    }
  }
}

void ExpressionDynamics::Next(const WindowView& w, ConstVectorRef u, VectorRef next,
                              ModelScratch* scratch) const {
  NextAt(w, u, w.time(), next, scratch);
}

void ExpressionDynamics::Jacobian(const WindowView& w, ConstVectorRef u, MatrixRef jacobian,
                                  ModelScratch* scratch) const {
  JacobianAt(w, u, w.time(), jacobian, scratch);
}

void ExpressionDynamics::HessianContraction(const WindowView& w, ConstVectorRef u,
                                            ConstVectorRef lambda, MatrixRef hessian,
                                            ModelScratch* scratch) const {
  HessianContractionAt(w, u, w.time(), lambda, hessian, scratch);
}

void ExpressionDynamics::NextAt(const WindowView& w, ConstVectorRef u, double t, VectorRef next,
                                ModelScratch* scratch) const {
  if (implicit_) return implicit_->NextAt(w, u, t, next, scratch);
  std::unique_ptr<ModelScratch> temporary;
  double* regs = ScratchOf(scratch, temporary).next.data();
  LoadInputs(next_, w, u, t, nullptr, regs);
  next_.program.Run(regs);
  for (const Store& s : next_.stores) next[s.row] = regs[s.reg];
}

void ExpressionDynamics::JacobianAt(const WindowView& w, ConstVectorRef u, double t,
                                    MatrixRef jacobian, ModelScratch* scratch) const {
  if (implicit_) return implicit_->JacobianAt(w, u, t, jacobian, scratch);
  std::unique_ptr<ModelScratch> temporary;
  double* regs = ScratchOf(scratch, temporary).jacobian.data();
  LoadInputs(jacobian_, w, u, t, nullptr, regs);
  jacobian_.program.Run(regs);
  jacobian.setZero();
  for (const Store& s : jacobian_.stores) jacobian(s.row, s.col) = regs[s.reg];
}

void ExpressionDynamics::HessianContractionAt(const WindowView& w, ConstVectorRef u, double t,
                                              ConstVectorRef lambda, MatrixRef hessian,
                                              ModelScratch* scratch) const {
  if (implicit_) return implicit_->HessianContractionAt(w, u, t, lambda, hessian, scratch);
  std::unique_ptr<ModelScratch> temporary;
  double* regs = ScratchOf(scratch, temporary).hessian.data();
  LoadInputs(hessian_, w, u, t, lambda.data(), regs);
  hessian_.program.Run(regs);
  hessian.setZero();
  for (const Store& s : hessian_.stores)
    hessian(s.row, s.col) = hessian(s.col, s.row) = regs[s.reg];
}

void ExpressionDynamics::CountClampedDelays(const WindowView& w, ConstVectorRef u, double t,
                                            int* counts, ModelScratch* scratch) const {
  if (varying_.empty()) return;
  std::unique_ptr<ModelScratch> temporary;
  double* regs = ScratchOf(scratch, temporary).delays.data();
  LoadInputs(delays_, w, u, t, nullptr, regs);
  delays_.program.Run(regs);
  for (const Store& s : delays_.stores) {
    const double steps = regs[s.reg];
    if (!(steps >= 0 && steps <= max_delay_steps_)) ++counts[s.row];  // NaN counts too
  }
}

std::vector<std::string> ExpressionDynamics::ClampedDelayWarnings(const Matrix& states,
                                                                  const Matrix& controls,
                                                                  double dt) const {
  std::vector<std::string> warnings;
  if (varying_.empty()) return warnings;
  std::vector<int> counts(varying_.size(), 0);
  auto scratch = CreateScratch();
  const int steps = static_cast<int>(controls.cols());
  for (int i = 0; i < steps; ++i)
    CountClampedDelays(WindowView(states.col(k_ + i).data(), n_, k_, i * dt), controls.col(i),
                       i * dt, counts.data(), scratch.get());
  for (size_t d = 0; d < varying_.size(); ++d) {
    if (counts[d] == 0) continue;
    warnings.push_back("the delay " + varying_[d] + " left [0, max_delay] (" +
                       std::to_string(max_delay_steps_) + " steps) at " +
                       std::to_string(counts[d]) + " of " + std::to_string(steps) +
                       " steps of the returned trajectory and was clamped there (raise "
                       "model.max_delay or bound what the delay depends on)");
  }
  return warnings;
}

std::shared_ptr<const ExpressionDynamics> CompileModel(const ModelSpec& spec) {
  try {
    return ExpressionDynamics::Compile(spec);
  } catch (const GraphTooLarge& e) {
    throw ExpressionError(
        {{Part::kModel, -1, "", 0,
          "a model whose equations and their first and second derivatives take at most " +
              std::to_string(e.budget) + " operations to build",
          "more (split the expressions or use fewer delayed states)", ""}});
  }
}

}  // namespace ddpd::expr
