// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/expr/implicit_dynamics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace ddpd::expr {

struct ImplicitDynamics::Scratch final : ModelScratch {
  explicit Scratch(const ImplicitDynamics& model)
      : predictor(model.predictor_.program.NewRegisters()),
        residual(model.residual_.program.NewRegisters()),
        gz(model.gz_.program.NewRegisters()),
        hessian(model.hessian_.program.NewRegisters()),
        y(model.n_),
        g(model.n_),
        mu(model.n_),
        pivots(model.n_),
        lu(model.n_, model.n_),
        yz(model.n_, model.nz_),
        hw(model.n_ + model.nz_, model.n_ + model.nz_),
        hzy_yz(model.nz_, model.nz_),
        hyy_yz(model.n_, model.nz_) {}
  std::vector<double> predictor, residual, gz, hessian;
  Vector y, g, mu;
  std::vector<int> pivots;
  Matrix lu;      // g_y, then its LU factors in place (unit lower L below the diagonal)
  Matrix yz;      // f_z = -g_y^{-1} g_z
  Matrix hw;      // mu . g_ww over w = (y, z)
  Matrix hzy_yz;  // mu . g_zy f_z
  Matrix hyy_yz;  // mu . g_yy f_z
  int iterations = 0;
};

namespace {

std::string Fmt(double v) {
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.12g", v);
  return buffer;
}

const char* MethodName(ModelSpec::Method method) {
  return method == ModelSpec::Method::kTrapezoidal ? "trapezoidal" : "implicit_euler";
}

// In-place LU with partial pivoting of the n x n a; false when a pivot is zero, not finite, or
// below rounding level relative to the largest entry (then g_y is singular as far as a double
// can tell and a Newton step would be noise).
bool Factorise(Matrix& a, std::vector<int>& pivots) {
  const int n = static_cast<int>(a.rows());
  const double scale = a.cwiseAbs().maxCoeff();
  if (!(scale > 0) || !std::isfinite(scale)) return false;
  const double tiny = n * std::numeric_limits<double>::epsilon() * scale;
  for (int c = 0; c < n; ++c) {
    int p = c;
    for (int r = c + 1; r < n; ++r)
      if (std::abs(a(r, c)) > std::abs(a(p, c))) p = r;
    pivots[c] = p;
    if (!(std::abs(a(p, c)) > tiny)) return false;
    if (p != c) a.row(p).swap(a.row(c));
    const double inverse = 1.0 / a(c, c);
    for (int r = c + 1; r < n; ++r) {
      const double l = a(r, c) *= inverse;
      if (l != 0)
        for (int j = c + 1; j < n; ++j) a(r, j) -= l * a(c, j);
    }
  }
  return true;
}

// x <- A^{-1} x with A = P^T L U factorised by Factorise.
template <class V>
void SolveLu(const Matrix& lu, const std::vector<int>& pivots, V&& x) {
  const int n = static_cast<int>(lu.rows());
  for (int c = 0; c < n; ++c)
    if (pivots[c] != c) std::swap(x[c], x[pivots[c]]);
  for (int r = 1; r < n; ++r) {
    double sum = x[r];
    for (int j = 0; j < r; ++j) sum -= lu(r, j) * x[j];
    x[r] = sum;
  }
  for (int r = n - 1; r >= 0; --r) {
    double sum = x[r];
    for (int j = r + 1; j < n; ++j) sum -= lu(r, j) * x[j];
    x[r] = sum / lu(r, r);
  }
}

// x <- A^{-T} x: A^T = U^T L^T P, so solve U^T, then L^T, then undo the row swaps backwards.
void SolveLuTransposed(const Matrix& lu, const std::vector<int>& pivots, Vector& x) {
  const int n = static_cast<int>(lu.rows());
  for (int r = 0; r < n; ++r) {
    double sum = x[r];
    for (int j = 0; j < r; ++j) sum -= lu(j, r) * x[j];
    x[r] = sum / lu(r, r);
  }
  for (int r = n - 2; r >= 0; --r) {
    double sum = x[r];
    for (int j = r + 1; j < n; ++j) sum -= lu(j, r) * x[j];
    x[r] = sum;
  }
  for (int c = n - 1; c >= 0; --c)
    if (pivots[c] != c) std::swap(x[c], x[pivots[c]]);
}

}  // namespace

std::shared_ptr<const ImplicitDynamics> ImplicitDynamics::Compile(const ModelSpec& spec, Graph& g,
                                                                  SymbolTable& symbols,
                                                                  const std::vector<int>& rhs) {
  const int n = static_cast<int>(spec.states.size());
  const int m = static_cast<int>(spec.controls.size());
  const std::string method = MethodName(spec.method);
  std::vector<ExpressionIssue> issues;
  if (!(spec.newton_tolerance > 0) || !std::isfinite(spec.newton_tolerance))
    issues.push_back({Part::kModel, -1, "newton_tolerance", 0, "a Newton tolerance > 0 (finite)",
                      Fmt(spec.newton_tolerance), ""});
  if (spec.newton_max_iterations < 1)
    issues.push_back({Part::kModel, -1, "newton_max_iterations", 0, "a Newton iteration limit >= 1",
                      std::to_string(spec.newton_max_iterations), ""});
  // What this step is written for: F of whole-step lags of the model's own states, of the
  // current controls and of t. Anything else the parser may give (past controls, delays that
  // vary) needs its own rule at t_i + dt.
  if (spec.max_delay > 0)
    issues.push_back({Part::kModel, -1, "integrator", 0,
                      "an explicit integrator (euler or rk4) for a delay that varies "
                      "(model.max_delay)",
                      method, ""});
  const int parsed = symbols.size();
  bool refused_symbol = false;
  for (int sym = 0; sym < parsed && !refused_symbol; ++sym) {
    const Symbol& s = symbols[sym];
    const bool ok = (s.kind == Symbol::Kind::kState && s.index < n && s.lag >= 0) ||
                    (s.kind == Symbol::Kind::kControl && s.index < m && s.lag == 0) ||
                    s.kind == Symbol::Kind::kTime;
    if (!ok) {
      refused_symbol = true;
      issues.push_back({Part::kModel, -1, "integrator", 0,
                        "an explicit integrator (euler or rk4) for a model that reads past "
                        "controls or delays between window slots",
                        method, ""});
    }
  }
  if (!issues.empty()) throw ExpressionError(std::move(issues));

  const bool trapezoidal = spec.method == ModelSpec::Method::kTrapezoidal;
  const double dt = spec.dt;
  // F at t_i + dt: the parsed lag l becomes l - 1, lag 0 the unknown y (auxiliary symbols
  // 0..n-1; n..2n-1 are mu).
  std::vector<int> y(n), x(n);
  for (int s = 0; s < n; ++s) {
    y[s] = g.Variable(symbols.Auxiliary(s));
    x[s] = g.Variable(symbols.State(s, 0));
  }
  const int time = symbols.Time();
  std::vector<int> replacement(std::max(parsed, time + 1), -1);
  for (int sym = 0; sym < parsed; ++sym) {
    const Symbol s = symbols[sym];
    if (s.kind != Symbol::Kind::kState) continue;
    replacement[sym] = s.lag == 0 ? y[s.index] : g.Variable(symbols.State(s.index, s.lag - 1));
  }
  replacement[time] = g.Add(g.Variable(time), g.Constant(dt));
  const std::vector<int> f1 = g.Substitute(rhs, replacement);
  // The predictor: an explicit Euler step with F read as at t_i + dt but x_i for y, so that it
  // reads no window block that g does not (F at t_i would add the lags l to implicit_euler's).
  std::vector<int> at_x(symbols.size(), -1);
  for (int s = 0; s < n; ++s) at_x[symbols.Auxiliary(s)] = x[s];
  const std::vector<int> f1_at_x = g.Substitute(f1, at_x);
  const int dt_node = g.Constant(dt), half_dt = g.Constant(0.5 * dt);
  std::vector<int> residual(n), predictor(n);
  for (int s = 0; s < n; ++s) {
    const int step = trapezoidal ? g.Mul(half_dt, g.Add(rhs[s], f1[s])) : g.Mul(dt_node, f1[s]);
    residual[s] = g.Sub(g.Sub(y[s], x[s]), step);
    predictor[s] = g.Add(x[s], g.Mul(dt_node, f1_at_x[s]));
  }

  auto model = std::shared_ptr<ImplicitDynamics>(new ImplicitDynamics());
  model->n_ = n;
  model->m_ = m;
  model->tolerance_ = spec.newton_tolerance;
  model->max_iterations_ = spec.newton_max_iterations;
  // Active blocks: the window lags g and the predictor read (always 0: x_i is in g).
  std::vector<int> lags{0};
  {
    std::vector<int> roots = residual;
    roots.insert(roots.end(), predictor.begin(), predictor.end());
    const std::vector<char> reach = g.Reachable(roots);
    for (int id = 0; id < g.size(); ++id) {
      if (!reach[id] || g.node(id).op != Op::kVar) continue;
      const Symbol& s = symbols[g.node(id).a];
      if (s.kind == Symbol::Kind::kState) lags.push_back(s.lag);
      if (s.kind == Symbol::Kind::kTime) model->uses_time_ = true;
    }
  }
  std::sort(lags.begin(), lags.end());
  lags.erase(std::unique(lags.begin(), lags.end()), lags.end());
  model->active_ = lags;
  model->k_ = std::max(lags.back(), spec.min_window);
  const int A = static_cast<int>(lags.size());
  model->nz_ = A * n + m;

  // w = (y, z): y_s at column s, z as the solver stacks it at n + (a n + s) and n + A n + c.
  std::vector<int> w_symbol, w_column;
  for (int s = 0; s < n; ++s) {
    w_symbol.push_back(symbols.Auxiliary(s));
    w_column.push_back(s);
  }
  for (int a = 0; a < A; ++a)
    for (int s = 0; s < n; ++s) {
      w_symbol.push_back(symbols.State(s, lags[a]));
      w_column.push_back(n + a * n + s);
    }
  for (int c = 0; c < m; ++c) {
    w_symbol.push_back(symbols.Control(c));
    w_column.push_back(n + A * n + c);
  }
  std::vector<int> mu(n);
  for (int p = 0; p < n; ++p) mu[p] = g.Variable(symbols.Auxiliary(n + p));

  // Derivatives, sparse: (row, column, node) of the entries that are not zero.
  struct Entry {
    int row, col, node;
  };
  std::vector<Entry> gy, gz, hess;
  {
    const auto by_symbol = g.SparseDerivatives(residual, w_symbol);
    for (size_t v = 0; v < w_symbol.size(); ++v)
      for (const auto& [row, node] : by_symbol[v]) {
        if (w_column[v] < n)
          gy.push_back({row, w_column[v], node});
        else
          gz.push_back({row, w_column[v] - n, node});
      }
  }
  {
    const std::vector<int> gradient = g.Gradient(residual, mu, w_symbol);
    const auto by_symbol = g.SparseDerivatives(gradient, w_symbol);
    for (size_t v = 0; v < w_symbol.size(); ++v)
      for (const auto& [c, node] : by_symbol[v])
        if (w_column[c] <= w_column[v]) hess.push_back({w_column[c], w_column[v], node});
  }

  const auto compile = [&](const std::vector<int>& outputs, const std::vector<Entry>& where) {
    Compiled c;
    c.program = Program(g, outputs, symbols.size());
    for (int sym = 0; sym < symbols.size(); ++sym) {
      const int reg = c.program.input_register(sym);
      if (reg < 0) continue;
      const Symbol& s = symbols[sym];
      using Source = Input::Source;
      switch (s.kind) {
        case Symbol::Kind::kState:
          c.loads.push_back({Source::kState, reg, s.index, s.lag});
          break;
        case Symbol::Kind::kControl:
          c.loads.push_back({Source::kControl, reg, s.index, 0});
          break;
        case Symbol::Kind::kTime:
          c.loads.push_back({Source::kTime, reg, 0, 0});
          break;
        case Symbol::Kind::kAuxiliary:
          c.loads.push_back(s.index < n ? Input{Source::kNext, reg, s.index, 0}
                                        : Input{Source::kMu, reg, s.index - n, 0});
          break;
      }
    }
    for (size_t o = 0; o < outputs.size(); ++o)
      c.stores.push_back(
          {c.program.output_register(static_cast<int>(o)), where[o].row, where[o].col});
    return c;
  };
  const auto nodes_of = [](const std::vector<Entry>& entries) {
    std::vector<int> nodes;
    for (const Entry& e : entries) nodes.push_back(e.node);
    return nodes;
  };
  {
    std::vector<Entry> where;
    for (int s = 0; s < n; ++s) where.push_back({s, 0, predictor[s]});
    model->predictor_ = compile(predictor, where);
  }
  {
    // g at column -1, g_y at its own columns: one program, since Newton needs both per step.
    std::vector<Entry> where;
    for (int s = 0; s < n; ++s) where.push_back({s, -1, residual[s]});
    where.insert(where.end(), gy.begin(), gy.end());
    model->residual_ = compile(nodes_of(where), where);
  }
  model->gz_ = compile(nodes_of(gz), gz);
  model->hessian_ = compile(nodes_of(hess), hess);
  return model;
}

std::unique_ptr<ModelScratch> ImplicitDynamics::CreateScratch() const {
  return std::make_unique<Scratch>(*this);
}

int ImplicitDynamics::LastIterations(const ModelScratch& scratch) {
  return static_cast<const Scratch&>(scratch).iterations;
}

ImplicitDynamics::Scratch& ImplicitDynamics::ScratchOf(
    ModelScratch* scratch, std::unique_ptr<ModelScratch>& temporary) const {
  if (!scratch) scratch = (temporary = CreateScratch()).get();
  return *static_cast<Scratch*>(scratch);
}

void ImplicitDynamics::Load(const Compiled& c, const WindowView& w, ConstVectorRef u, double t,
                            Scratch& s, double* regs) const {
  const double* newest = w.block(0).data();
  for (const Input& l : c.loads) {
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
      case Input::Source::kNext:
        regs[l.reg] = s.y[l.index];
        break;
      case Input::Source::kMu:
        regs[l.reg] = s.mu[l.index];
        break;
    }
  }
}

bool ImplicitDynamics::EvaluateResidual(const WindowView& w, ConstVectorRef u, double t,
                                        Scratch& s) const {
  double* regs = s.residual.data();
  Load(residual_, w, u, t, s, regs);
  residual_.program.Run(regs);
  s.lu.setZero();
  for (const Store& st : residual_.stores) {
    if (st.col < 0)
      s.g[st.row] = regs[st.reg];
    else
      s.lu(st.row, st.col) = regs[st.reg];
  }
  return s.g.allFinite() && s.lu.allFinite();
}

bool ImplicitDynamics::Solve(const WindowView& w, ConstVectorRef u, double t, Scratch& s,
                             bool at_solution) const {
  s.iterations = -1;
  {
    double* regs = s.predictor.data();
    Load(predictor_, w, u, t, s, regs);
    predictor_.program.Run(regs);
    for (const Store& st : predictor_.stores) s.y[st.row] = regs[st.reg];
  }
  if (!s.y.allFinite()) return false;
  for (int iteration = 1; iteration <= max_iterations_; ++iteration) {
    if (!EvaluateResidual(w, u, t, s) || !Factorise(s.lu, s.pivots)) return false;
    SolveLu(s.lu, s.pivots, s.g);  // s.g = g_y^{-1} g = -dy
    s.y -= s.g;
    if (!s.y.allFinite()) return false;
    if (s.g.lpNorm<Eigen::Infinity>() <= tolerance_ * (1 + s.y.lpNorm<Eigen::Infinity>())) {
      s.iterations = iteration;
      if (!at_solution) return true;
      // The derivatives are taken at the y that Next returns, so g_y there.
      if (!EvaluateResidual(w, u, t, s) || !Factorise(s.lu, s.pivots)) {
        s.iterations = -1;
        return false;
      }
      return true;
    }
  }
  return false;
}

void ImplicitDynamics::SolveSensitivity(const WindowView& w, ConstVectorRef u, double t,
                                        Scratch& s) const {
  double* regs = s.gz.data();
  Load(gz_, w, u, t, s, regs);
  gz_.program.Run(regs);
  s.yz.setZero();
  for (const Store& st : gz_.stores) s.yz(st.row, st.col) = -regs[st.reg];
  for (int c = 0; c < nz_; ++c) SolveLu(s.lu, s.pivots, s.yz.col(c));
}

void ImplicitDynamics::NextAt(const WindowView& w, ConstVectorRef u, double t, VectorRef next,
                              ModelScratch* scratch) const {
  std::unique_ptr<ModelScratch> temporary;
  Scratch& s = ScratchOf(scratch, temporary);
  if (Solve(w, u, t, s, false))
    next = s.y;
  else
    next.setConstant(std::numeric_limits<double>::quiet_NaN());
}

void ImplicitDynamics::JacobianAt(const WindowView& w, ConstVectorRef u, double t,
                                  MatrixRef jacobian, ModelScratch* scratch) const {
  std::unique_ptr<ModelScratch> temporary;
  Scratch& s = ScratchOf(scratch, temporary);
  if (!Solve(w, u, t, s, true)) {
    jacobian.setConstant(std::numeric_limits<double>::quiet_NaN());
    return;
  }
  SolveSensitivity(w, u, t, s);
  jacobian = s.yz;
}

void ImplicitDynamics::HessianContractionAt(const WindowView& w, ConstVectorRef u, double t,
                                            ConstVectorRef lambda, MatrixRef hessian,
                                            ModelScratch* scratch) const {
  std::unique_ptr<ModelScratch> temporary;
  Scratch& s = ScratchOf(scratch, temporary);
  if (!Solve(w, u, t, s, true)) {
    hessian.setConstant(std::numeric_limits<double>::quiet_NaN());
    return;
  }
  SolveSensitivity(w, u, t, s);
  s.mu = lambda;
  SolveLuTransposed(s.lu, s.pivots, s.mu);
  double* regs = s.hessian.data();
  Load(hessian_, w, u, t, s, regs);
  hessian_.program.Run(regs);
  s.hw.setZero();
  for (const Store& st : hessian_.stores)
    s.hw(st.row, st.col) = s.hw(st.col, st.row) = regs[st.reg];
  // Plain loops: the sizes are small and a library product may take heap workspace.
  const int n = n_, nz = nz_;
  for (int a = 0; a < nz; ++a)
    for (int b = 0; b < nz; ++b) {
      double sum = 0;
      for (int r = 0; r < n; ++r) sum += s.hw(n + a, r) * s.yz(r, b);
      s.hzy_yz(a, b) = sum;
    }
  for (int r = 0; r < n; ++r)
    for (int b = 0; b < nz; ++b) {
      double sum = 0;
      for (int q = 0; q < n; ++q) sum += s.hw(r, q) * s.yz(q, b);
      s.hyy_yz(r, b) = sum;
    }
  for (int a = 0; a < nz; ++a)
    for (int b = a; b < nz; ++b) {
      double sum = s.hw(n + a, n + b) + s.hzy_yz(a, b) + s.hzy_yz(b, a);
      for (int r = 0; r < n; ++r) sum += s.yz(r, a) * s.hyy_yz(r, b);
      hessian(a, b) = hessian(b, a) = -sum;
    }
}

}  // namespace ddpd::expr
