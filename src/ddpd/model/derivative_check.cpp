// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/model/derivative_check.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "ddpd/core/random_bits.hpp"

namespace ddpd {
namespace {

constexpr uint64_t kCheckSalt = 0xC4EC4D3A1Bull;  // keeps these streams apart from other uses

// Worst |a - n| / (1 + |n|) over the entries.
double RelativeError(const Matrix& analytic, const Matrix& numeric) {
  return ((analytic - numeric).cwiseAbs().array() / (1.0 + numeric.cwiseAbs().array())).maxCoeff();
}

class Recorder {
 public:
  DerivativeBlockCheck& Block(const std::string& name) {
    for (auto& b : blocks_)
      if (b.block == name) return b;
    blocks_.push_back({name});
    return blocks_.back();
  }
  void Add(const std::string& name, double error, int point, int step) {
    DerivativeBlockCheck& b = Block(name);
    ++b.checked;
    // A non-finite error (a NaN derivative) counts as the worst possible.
    if (!std::isfinite(error)) error = std::numeric_limits<double>::infinity();
    if (b.checked == 1 || error > b.error) {
      b.error = error;
      b.point = point;
      b.step = step;
    }
  }
  std::vector<DerivativeBlockCheck> blocks_;
};

struct Point {
  Matrix window;  // n x (k+1), oldest first (column k is x_i)
  Vector u;       // m (empty for the terminal cost)
  double time = 0;
  WindowView View() const {
    return WindowView(window.data() + (window.cols() - 1) * window.rows(),
                      static_cast<int>(window.rows()), static_cast<int>(window.cols()) - 1, time);
  }
  // Entry r of block j (x_{i-j}).
  double& State(int j, int r) { return window(r, window.cols() - 1 - j); }
};

void CheckDynamics(const DelayedDynamics& f, Point& p, const Vector& lambda, double step, int point,
                   int i, Recorder& out) {
  const int n = f.state_dim(), m = f.control_dim(), s = f.stacked_dim();
  const auto scratch = f.CreateScratch();
  Matrix jacobian(n, s), hessian(s, s);
  f.Jacobian(p.View(), p.u, jacobian, scratch.get());
  f.HessianContraction(p.View(), p.u, lambda, hessian, scratch.get());
  Matrix numeric_jacobian(n, s), numeric_hessian(s, s);
  Vector up(n), down(n);
  Matrix jac_up(n, s), jac_down(n, s);
  // Column c of z = (x^{a_0}, ..., x^{a_{A-1}}, u).
  for (int c = 0; c < s; ++c) {
    double& z = c < s - m ? p.State(f.active_blocks()[c / n], c % n) : p.u[c - (s - m)];
    const double saved = z, h = step * (1.0 + std::abs(saved));
    z = saved + h;
    f.Next(p.View(), p.u, up, scratch.get());
    f.Jacobian(p.View(), p.u, jac_up, scratch.get());
    z = saved - h;
    f.Next(p.View(), p.u, down, scratch.get());
    f.Jacobian(p.View(), p.u, jac_down, scratch.get());
    z = saved;
    numeric_jacobian.col(c) = (up - down) / (2 * h);
    numeric_hessian.col(c) = (jac_up - jac_down).transpose() * lambda / (2 * h);
  }
  for (int a = 0; a < f.num_active(); ++a)
    out.Add("f_x[j=" + std::to_string(f.active_blocks()[a]) + "]",
            RelativeError(jacobian.middleCols(a * n, n), numeric_jacobian.middleCols(a * n, n)),
            point, i);
  out.Add("f_u", RelativeError(jacobian.rightCols(m), numeric_jacobian.rightCols(m)), point, i);
  out.Add("lambda.f_zz", RelativeError(hessian, numeric_hessian), point, i);
}

// Stage (m > 0) or terminal (u empty) cost: gradient from values, Hessian from gradients. The
// full state Hessian and the full state-control Hessian are differenced, so the structure the
// solver relies on is checked too: every block the cost does not declare (an off-diagonal block
// not in coupling(), L_{x^j u} for j >= 1 not in it) must be zero. A coupled cost's declared
// blocks are also reported one by one.
// name: "L" for the cost, "g<c>" for constraint c (1-based); its blocks are name_x, name_xx,
// name_u, ... and name_N,x, name_N,xx for a terminal function (L_N,x as before).
void CheckCost(const WindowCost& cost, Point& p, double step, bool terminal, int point, int i,
               Recorder& out, const std::string& name = "L") {
  const int n = static_cast<int>(p.window.rows()), blocks = static_cast<int>(p.window.cols());
  const int m = static_cast<int>(p.u.size());
  CostDerivatives analytic, plus, minus;
  for (CostDerivatives* d : {&analytic, &plus, &minus}) {
    d->Resize(n, m, blocks);
    d->FitCoupling(n, m, cost.coupling());
  }
  const auto scratch = cost.CreateScratch();
  cost.Derivatives(p.View(), p.u, analytic, scratch.get());
  const int states = n * blocks;
  Matrix numeric_gradient(n, blocks);
  Vector numeric_control_gradient(m);
  Matrix numeric_state_hessian(states, states), numeric_cross(states, m),
      numeric_control_hessian(m, m);
  const auto flat = [&](const Matrix& g) { return Eigen::Map<const Vector>(g.data(), g.size()); };
  for (int c = 0; c < states + m; ++c) {
    const int j = c / n, r = c % n;
    double& z = c < states ? p.State(j, r) : p.u[c - states];
    const double saved = z, h = step * (1.0 + std::abs(saved));
    z = saved + h;
    const double value_up = cost.Value(p.View(), p.u, scratch.get());
    cost.Derivatives(p.View(), p.u, plus, scratch.get());
    z = saved - h;
    const double value_down = cost.Value(p.View(), p.u, scratch.get());
    cost.Derivatives(p.View(), p.u, minus, scratch.get());
    z = saved;
    const double slope = (value_up - value_down) / (2 * h);
    if (c < states) {
      numeric_gradient(r, j) = slope;
      numeric_state_hessian.col(c) =
          (flat(plus.state_gradient) - flat(minus.state_gradient)) / (2 * h);
      if (m > 0)  // d2L / dx^j_r du
        numeric_cross.row(c) =
            ((plus.control_gradient - minus.control_gradient) / (2 * h)).transpose();
    } else {
      numeric_control_gradient[c - states] = slope;
      numeric_control_hessian.col(c - states) =
          (plus.control_gradient - minus.control_gradient) / (2 * h);
    }
  }
  // The analytic Hessians: block j of state_hessian on the diagonal, the declared pairs off it;
  // cross_hessian in block 0 of L_xu, the declared blocks below it.
  const CostCoupling& coupling = cost.coupling();
  Matrix analytic_state_hessian = Matrix::Zero(states, states);
  for (int j = 0; j < blocks; ++j)
    if (cost.HasStateHessianBlock(j))
      analytic_state_hessian.block(j * n, j * n, n, n) =
          analytic.state_hessian.middleCols(j * n, n);
  for (size_t q = 0; q < coupling.state_pairs.size(); ++q) {
    const auto [j, l] = coupling.state_pairs[q];
    const auto block = analytic.pair_hessian.middleCols(static_cast<Eigen::Index>(q) * n, n);
    analytic_state_hessian.block(j * n, l * n, n, n) = block;
    analytic_state_hessian.block(l * n, j * n, n, n) = block.transpose();
  }
  Matrix analytic_cross = Matrix::Zero(states, m);
  analytic_cross.topRows(n) = analytic.cross_hessian;
  for (size_t q = 0; q < coupling.control_blocks.size(); ++q)
    analytic_cross.middleRows(coupling.control_blocks[q] * n, n) =
        analytic.block_cross_hessian.middleCols(static_cast<Eigen::Index>(q) * m, m);
  const std::string prefix = name + (terminal ? "_N," : "_");
  out.Add(prefix + "x", RelativeError(analytic.state_gradient, numeric_gradient), point, i);
  out.Add(prefix + "xx", RelativeError(analytic_state_hessian, numeric_state_hessian), point, i);
  if (m > 0) {
    out.Add(name + "_u", RelativeError(analytic.control_gradient, numeric_control_gradient), point,
            i);
    out.Add(name + "_ux", RelativeError(analytic_cross, numeric_cross), point, i);
    out.Add(name + "_uu", RelativeError(analytic.control_hessian, numeric_control_hessian), point,
            i);
  }
  for (const auto& [j, l] : coupling.state_pairs)
    out.Add(prefix + "xx[" + std::to_string(j) + "," + std::to_string(l) + "]",
            RelativeError(analytic_state_hessian.block(j * n, l * n, n, n),
                          numeric_state_hessian.block(j * n, l * n, n, n)),
            point, i);
  if (m > 0)
    for (int j : coupling.control_blocks)
      out.Add(
          name + "_ux[" + std::to_string(j) + "]",
          RelativeError(analytic_cross.middleRows(j * n, n), numeric_cross.middleRows(j * n, n)),
          point, i);
}

}  // namespace

double DerivativeCheckBytes(const Problem& problem) {
  const double n = problem.state_dim(), m = problem.control_dim(), k = problem.num_delays();
  const double s = problem.dynamics->stacked_dim(), states = n * (k + 1);
  constexpr double kDouble = 8;
  // CheckDynamics: hessian and numeric_hessian (s x s), jacobian, numeric_jacobian, jac_up,
  // jac_down (n x s), up, down, lambda (n).
  const double dynamics = 2 * s * s + 4 * n * s + 3 * n;
  // CheckCost: analytic_state_hessian and numeric_state_hessian (states x states), three
  // CostDerivatives (n x (k+1), m, n x n(k+1), n x m, m x m), the differenced gradients and the
  // analytic and numeric state-control Hessians (states x m); a coupled cost's few cross blocks
  // are not counted.
  const double derivatives = states + m + n * states + n * m + m * m;
  const double cost = 2 * states * states + 3 * derivatives + states + 2 * states * m + m * m + m;
  // The point: a window n x (k+1) and u; the models' scratch (registers) is small beside these.
  const double point = states + m;
  // The two checks run one after the other; the larger is what is live at once.
  return kDouble * (std::max(dynamics, cost) + point);
}

bool DerivativeCheckReport::passed() const {
  for (const auto& b : blocks)
    if (!(b.error <= tolerance)) return false;
  return !blocks.empty();
}

DerivativeCheckReport CheckDerivatives(const Problem& problem, const Matrix& states,
                                       const Matrix& controls,
                                       const DerivativeCheckOptions& options) {
  const int n = problem.state_dim(), m = problem.control_dim(), k = problem.num_delays(),
            N = problem.horizon;
  if (states.rows() != n || states.cols() != N + 1 + k || controls.rows() != m ||
      controls.cols() != N)
    throw std::invalid_argument(
        "CheckDerivatives: states must be n x (N + 1 + k) and controls m x N");
  if (options.points < 0 || options.max_steps < 1 || !(options.step > 0) ||
      !(options.perturbation >= 0))
    throw std::invalid_argument(
        "CheckDerivatives: points >= 0, max_steps >= 1, step > 0, perturbation >= 0");
  std::vector<int> steps;
  const int count = std::min(N, options.max_steps);
  for (int s = 0; s < count; ++s) {
    const int i =
        count == 1 ? 0
                   : static_cast<int>(std::llround(static_cast<double>(s) * (N - 1) / (count - 1)));
    if (steps.empty() || steps.back() != i) steps.push_back(i);
  }
  Recorder out;
  for (int point = 0; point <= options.points; ++point) {
    RandomBits random(options.seed, static_cast<uint64_t>(point), kCheckSalt);
    const auto uniform = [&] { return 2.0 * random.UniformClosedOpen() - 1.0; };
    const auto perturb = [&](auto&& x) {
      if (point == 0) return;
      for (Eigen::Index e = 0; e < x.size(); ++e)
        x(e) += options.perturbation * (std::abs(x(e)) + 0.1) * uniform();
    };
    for (int i : steps) {
      Point p{states.middleCols(i, k + 1), controls.col(i), i * problem.time_step};
      perturb(p.window.reshaped());
      perturb(p.u);
      Vector lambda(n);
      for (int r = 0; r < n; ++r) lambda[r] = uniform();
      CheckDynamics(*problem.dynamics, p, lambda, options.step, point, i, out);
      CheckCost(*problem.stage_cost, p, options.step, false, point, i, out);
      for (size_t c = 0; c < problem.constraints.size(); ++c)
        if (problem.constraints[c].ImposedAt(i, N))
          CheckCost(*problem.constraints[c].stage, p, options.step, false, point, i, out,
                    "g" + std::to_string(c + 1));
    }
    Point terminal{states.middleCols(N, k + 1), Vector(0), N * problem.time_step};
    perturb(terminal.window.reshaped());
    CheckCost(*problem.terminal_cost, terminal, options.step, true, point, N, out);
    for (size_t c = 0; c < problem.constraints.size(); ++c)
      if (problem.constraints[c].ImposedAt(N, N))
        CheckCost(*problem.constraints[c].terminal, terminal, options.step, true, point, N, out,
                  "g" + std::to_string(c + 1));
  }
  return {out.blocks_, options.tolerance};
}

}  // namespace ddpd
