// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/solver/box_control_step.hpp"

#include <algorithm>
#include <cmath>

#include "ddpd/solver/small_cholesky.hpp"
#include "ddpd/solver/workspace_size.hpp"

namespace ddpd {
namespace {

double Sym(const Matrix& h, Eigen::Index r, Eigen::Index c) { return r >= c ? h(r, c) : h(c, r); }

double Clamp(double v, double lo, double hi) { return std::min(std::max(v, lo), hi); }

// 1/2 x^T h x + q^T x from the lower triangle of h.
double Value(const Matrix& h, const Vector& q, const Vector& x) {
  double v = 0;
  for (Eigen::Index c = 0; c < x.size(); ++c) {
    double row = 0.5 * h(c, c) * x[c];
    for (Eigen::Index r = c + 1; r < x.size(); ++r) row += h(r, c) * x[r];
    v += x[c] * (row + q[c]);
  }
  return v;
}

// Cholesky of h restricted to the free controls, into ws.factor's top-left corner.
bool FactorFreeBlock(const Matrix& h, BoxQpWorkspace& ws) {
  ws.num_free = 0;
  for (Eigen::Index c = 0; c < ws.free.size(); ++c)
    if (ws.free[c]) ws.free_index[ws.num_free++] = static_cast<int>(c);
  const auto free_block = [&](Eigen::Index i, Eigen::Index j) {
    return Sym(h, ws.free_index[i], ws.free_index[j]);
  };
  return FactorSmallCholesky(ws.num_free, free_block, ws.factor);
}

}  // namespace

BoxQpWorkspace::BoxQpWorkspace(int m)
    : gradient(m),
      trial(m),
      target(m),
      rhs(m),
      free(m),
      previous_free(m),
      free_index(m),
      factor(m, m) {}

void SolveFreeBlock(BoxQpWorkspace& ws) { SolveSmallCholesky(ws.num_free, ws.factor, ws.rhs); }

bool SolveBoxQp(const Matrix& h, const Vector& q, const Vector& lo, const Vector& hi, Vector& x,
                BoxQpWorkspace& ws, int max_iterations) {
  const Eigen::Index m = x.size();
  constexpr double kArmijo = 0.1, kBacktrack = 0.5, kMinStep = 1e-20;  // Tassa's boxQP values
  for (Eigen::Index c = 0; c < m; ++c) x[c] = Clamp(x[c], lo[c], hi[c]);
  bool factored = false, full_step = false;
  ws.iterations = 0;
  for (int iteration = 0; iteration < max_iterations; ++iteration) {
    for (Eigen::Index r = 0; r < m; ++r) {
      double g = q[r];
      for (Eigen::Index c = 0; c < m; ++c) g += Sym(h, r, c) * x[c];
      ws.gradient[r] = g;
      const bool at_lo = x[r] <= lo[r], at_hi = x[r] >= hi[r];
      ws.free[r] = !((at_lo && at_hi) || (at_lo && g > 0) || (at_hi && g < 0));
    }
    const bool same_set = factored && (ws.free == ws.previous_free).all();
    if (same_set && full_step) break;  // the face's exact solution, and it stays the face
    if (!same_set) {
      if (!FactorFreeBlock(h, ws)) return false;
      factored = true;
      ws.previous_free = ws.free;
    }
    if (ws.num_free == 0) break;  // every control at a bound pushing outwards: KKT holds
    ++ws.iterations;
    // Newton target on the free face: x_f = -h_ff^{-1} (q_f + h_fc x_c).
    for (int a = 0; a < ws.num_free; ++a) {
      const int r = ws.free_index[a];
      double sum = q[r];
      for (Eigen::Index c = 0; c < m; ++c)
        if (!ws.free[c]) sum += Sym(h, r, c) * x[c];
      ws.rhs[a] = -sum;
    }
    SolveFreeBlock(ws);
    double slope = 0;  // gradient . search direction (negative: h_ff is positive definite)
    for (int a = 0; a < ws.num_free; ++a)
      slope += ws.gradient[ws.free_index[a]] * (ws.rhs[a] - x[ws.free_index[a]]);
    if (!(slope < 0)) break;  // no descent left at rounding level
    const double value = Value(h, q, x);
    double step = 1;
    bool accepted = false, clipped = false;
    while (step >= kMinStep) {
      ws.trial = x;
      clipped = false;
      for (int a = 0; a < ws.num_free; ++a) {
        const int r = ws.free_index[a];
        const double v = step == 1 ? ws.rhs[a] : x[r] + step * (ws.rhs[a] - x[r]);
        ws.trial[r] = Clamp(v, lo[r], hi[r]);
        clipped = clipped || ws.trial[r] != v;
      }
      if ((Value(h, q, ws.trial) - value) / (step * slope) >= kArmijo) {
        accepted = true;
        break;
      }
      step *= kBacktrack;
    }
    if (!accepted) break;  // no decrease left: x is as good as rounding allows
    x = ws.trial;
    full_step = step == 1 && !clipped;
  }
  ws.free = ws.previous_free;  // the set ws.factor belongs to
  return factored;
}

namespace {

class BoxControlStep final : public ControlStep {
 public:
  BoxControlStep(std::unique_ptr<ControlStep> inner, const ControlBounds& bounds, int horizon)
      : inner_(std::move(inner)),
        bounds_(bounds),
        lo_(bounds.lower.size()),
        hi_(bounds.lower.size()),
        warm_(Matrix::Zero(bounds.lower.size(), horizon)),
        ws_(static_cast<int>(bounds.lower.size())) {}

  void BeginStep(int i, ConstVectorRef nominal_control) override {
    step_ = i;
    lo_ = bounds_.lower - nominal_control;
    hi_ = bounds_.upper - nominal_control;
    inner_->BeginStep(i, nominal_control);
  }

  void Reset() override {
    warm_.setZero();
    inner_->Reset();
  }

  ControlStepResult Compute(const Matrix& q_uu_reg, const Vector& q_u, const Matrix& q_wu_reg,
                            Vector& d, MatrixRef gains_t) override {
    const ControlStepResult unconstrained = inner_->Compute(q_uu_reg, q_u, q_wu_reg, d, gains_t);
    // Q~_uu not positive definite: the box QP needs only the free block to be (Tassa 2014), as
    // when a control clamped at a bound takes the indefinite direction.
    if (unconstrained.defined && (d.array() >= lo_.array() && d.array() <= hi_.array()).all()) {
      warm_.col(step_) = d;
      return unconstrained;
    }
    d = warm_.col(step_);
    if (!SolveBoxQp(q_uu_reg, q_u, lo_, hi_, d, ws_)) return {};
    warm_.col(step_) = d;
    // K^T: zero columns for the clamped controls; the free ones -Q~_wf Q~_ff^{-1}, row by row.
    const Eigen::Index m = d.size();
    for (Eigen::Index p = 0; p < q_wu_reg.rows(); ++p) {
      for (int a = 0; a < ws_.num_free; ++a) ws_.rhs[a] = q_wu_reg(p, ws_.free_index[a]);
      SolveFreeBlock(ws_);
      for (Eigen::Index c = 0; c < m; ++c) gains_t(p, c) = 0;
      for (int a = 0; a < ws_.num_free; ++a) gains_t(p, ws_.free_index[a]) = -ws_.rhs[a];
    }
    return {true, true};
  }

 private:
  std::unique_ptr<ControlStep> inner_;
  ControlBounds bounds_;
  Vector lo_, hi_;  // the bounds on d at the current step
  Matrix warm_;     // the last step computed at each i
  BoxQpWorkspace ws_;
  int step_ = 0;
};

}  // namespace

// BoxControlStep's bounds, lo_, hi_ and warm starts, and its BoxQpWorkspace (four vectors, two
// flag arrays, the index list and the factor).
WorkspaceSize BoxControlStepWorkspace(const SolverDimensions& d) {
  return {2 * d.m + 2 * d.m + d.m * d.horizon + 4 * d.m + d.m * d.m, 2 * d.m + 4 * d.m, 13};
}

std::unique_ptr<ControlStep> MakeBoxControlStep(std::unique_ptr<ControlStep> inner,
                                                const ControlBounds& bounds, int horizon) {
  return std::make_unique<BoxControlStep>(std::move(inner), bounds, horizon);
}

}  // namespace ddpd
