// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/constraints/augmented_lagrangian_cost.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace ddpd {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Index of pair (or block) in list, appending it if absent.
template <typename T>
int IndexIn(std::vector<T>& list, const T& item) {
  const auto it = std::find(list.begin(), list.end(), item);
  if (it != list.end()) return static_cast<int>(it - list.begin());
  list.push_back(item);
  return static_cast<int>(list.size()) - 1;
}

}  // namespace

PenaltyTerm Penalize(const Constraint& c, double g, double lambda, double rho) {
  PenaltyTerm t;
  const bool equality = c.type == ConstraintType::kEquality;
  if (c.soft == SoftPenalty::kL2) {
    const double excess = equality ? g : std::max(g, 0.0);
    t.value = c.soft_weight * excess * excess;
    t.slope = 2.0 * c.soft_weight * excess;
    t.curvature = (equality || g > 0) ? 2.0 * c.soft_weight : 0.0;
    t.multiplier = t.slope;
    return t;
  }
  const double hi = c.soft == SoftPenalty::kL1 ? c.soft_weight : kInf;
  const double lo = equality ? -hi : 0.0;
  const double y = lambda + rho * g;
  const double mu = std::min(std::max(y, lo), hi);
  const double shift = mu - lambda;
  t.value = mu * g - shift * shift / (2.0 * rho);
  t.slope = mu;
  t.curvature = (y > lo && y < hi) ? rho : 0.0;
  t.multiplier = mu;
  return t;
}

struct AugmentedLagrangianCost::Scratch final : CostScratch {
  std::unique_ptr<CostScratch> base;
  std::vector<std::unique_ptr<CostScratch>> functions;
  std::vector<CostDerivatives> derivatives;  // per term, sized for its function
};

AugmentedLagrangianCost::AugmentedLagrangianCost(
    std::shared_ptr<const WindowCost> base, const std::vector<Constraint>& constraints,
    bool terminal, int state_dim, int control_dim, int num_delays, int horizon, double time_step,
    std::shared_ptr<const AugmentedMultipliers> multipliers)
    : base_(std::move(base)),
      terminal_(terminal),
      n_(state_dim),
      m_(terminal ? 0 : control_dim),
      k_(num_delays),
      horizon_(horizon),
      time_step_(time_step),
      multipliers_(std::move(multipliers)),
      coupling_(base_->coupling()) {
  base_pairs_ = static_cast<int>(coupling_.state_pairs.size());
  base_blocks_ = static_cast<int>(coupling_.control_blocks.size());
  hessian_blocks_.assign(k_ + 1, 0);
  for (int j = 0; j <= k_; ++j) hessian_blocks_[j] = base_->HasStateHessianBlock(j);
  for (int c = 0; c < static_cast<int>(constraints.size()); ++c) {
    const Constraint& con = constraints[c];
    const WindowCost* function = terminal ? con.terminal.get() : con.stage.get();
    const bool imposed =
        terminal ? con.ImposedAt(horizon, horizon) : (con.steps != ConstraintSteps::kTerminal);
    if (!imposed || function == nullptr) continue;
    Term t{c, &con, function, {}, {}, {}, {}};
    const CostCoupling& own = function->coupling();
    for (const auto& pair : own.state_pairs)
      t.function_pairs.push_back(IndexIn(coupling_.state_pairs, pair));
    if (!terminal)
      for (int j : own.control_blocks)
        t.function_blocks.push_back(IndexIn(coupling_.control_blocks, j));
    for (size_t a = 0; a < con.blocks.size(); ++a)
      for (size_t b = a + 1; b < con.blocks.size(); ++b)
        t.outer_pairs.push_back(
            IndexIn(coupling_.state_pairs, std::make_pair(con.blocks[a], con.blocks[b])));
    if (!terminal && con.reads_controls)
      for (int j : con.blocks)
        if (j >= 1) t.outer_blocks.push_back(IndexIn(coupling_.control_blocks, j));
    for (int j = 0; j <= k_; ++j)
      if (function->HasStateHessianBlock(j)) hessian_blocks_[j] = 1;
    for (int j : con.blocks) hessian_blocks_[j] = 1;
    terms_.push_back(std::move(t));
  }
}

std::unique_ptr<CostScratch> AugmentedLagrangianCost::CreateScratch() const {
  auto s = std::make_unique<Scratch>();
  s->base = base_->CreateScratch();
  for (const Term& t : terms_) {
    s->functions.push_back(t.function->CreateScratch());
    CostDerivatives d;
    d.Resize(n_, m_, k_ + 1);
    d.FitCoupling(n_, m_, t.function->coupling());
    s->derivatives.push_back(std::move(d));
  }
  return s;
}

bool AugmentedLagrangianCost::HasStateHessianBlock(int j) const {
  return j >= 0 && j <= k_ && hessian_blocks_[j];
}

int AugmentedLagrangianCost::StepOf(const WindowView& w) const {
  if (terminal_) return horizon_;
  const int i = static_cast<int>(std::nearbyint(w.time() / time_step_));
  return std::min(std::max(i, 0), horizon_ - 1);
}

double AugmentedLagrangianCost::TermValue(const Term& t, const WindowView& w, ConstVectorRef u,
                                          int step, CostScratch* scratch, PenaltyTerm& term) const {
  const double g = t.constraint->sign * t.function->Value(w, u, scratch);
  term = Penalize(*t.constraint, g, multipliers_->lambda(step, t.index),
                  multipliers_->penalty[t.index]);
  return g;
}

double AugmentedLagrangianCost::Value(const WindowView& w, ConstVectorRef u,
                                      CostScratch* scratch) const {
  std::unique_ptr<CostScratch> temporary = scratch ? nullptr : CreateScratch();
  auto& s = static_cast<Scratch&>(scratch ? *scratch : *temporary);
  double value = base_->Value(w, u, s.base.get());
  const int step = StepOf(w);
  PenaltyTerm term;
  for (size_t e = 0; e < terms_.size(); ++e) {
    const Term& t = terms_[e];
    if (!t.constraint->ImposedAt(step, horizon_)) continue;
    TermValue(t, w, u, step, s.functions[e].get(), term);
    if (term.value != 0.0) value += term.value;  // an unbound term leaves the bits alone
  }
  return value;
}

void AugmentedLagrangianCost::Derivatives(const WindowView& w, ConstVectorRef u,
                                          CostDerivatives& out, CostScratch* scratch) const {
  std::unique_ptr<CostScratch> temporary = scratch ? nullptr : CreateScratch();
  auto& s = static_cast<Scratch&>(scratch ? *scratch : *temporary);
  out.FitCoupling(n_, m_, coupling_);  // sized already by every caller that does not allocate
  // A base cost writes only the blocks it declares (a quadratic cost on the current state leaves
  // the delayed blocks' Hessians as they were), and the terms below add into every block a
  // constraint reads: clear those first, or they pile up from call to call.
  out.state_gradient.setZero();
  base_->Derivatives(w, u, out, s.base.get());
  for (int j = 0; j <= k_; ++j)
    if (hessian_blocks_[j] && !base_->HasStateHessianBlock(j))
      out.state_hessian.middleCols(j * static_cast<Eigen::Index>(n_), n_).setZero();
  const Eigen::Index n = n_, m = m_;
  const Eigen::Index pairs = static_cast<Eigen::Index>(coupling_.state_pairs.size());
  const Eigen::Index blocks = static_cast<Eigen::Index>(coupling_.control_blocks.size());
  if (pairs > base_pairs_)
    out.pair_hessian.middleCols(base_pairs_ * n, (pairs - base_pairs_) * n).setZero();
  if (blocks > base_blocks_)
    out.block_cross_hessian.middleCols(base_blocks_ * m, (blocks - base_blocks_) * m).setZero();
  const int step = StepOf(w);
  PenaltyTerm term;
  for (size_t e = 0; e < terms_.size(); ++e) {
    const Term& t = terms_[e];
    if (!t.constraint->ImposedAt(step, horizon_)) continue;
    TermValue(t, w, u, step, s.functions[e].get(), term);
    if (term.slope == 0.0 && term.curvature == 0.0) continue;
    CostDerivatives& d = s.derivatives[e];
    t.function->Derivatives(w, u, d, s.functions[e].get());
    // d is of the function f, g = sign f: first-order terms scale by psi' sign, the outer
    // product by psi'' (sign^2 = 1).
    const double a = term.slope * t.constraint->sign;
    const double r = term.curvature;
    const std::vector<int>& blocks_read = t.constraint->blocks;
    const bool reads_u = m > 0 && t.constraint->reads_controls;
    for (int j : blocks_read) out.state_gradient.col(j) += a * d.state_gradient.col(j);
    if (reads_u) out.control_gradient += a * d.control_gradient;
    if (a != 0.0) {
      for (int j = 0; j <= k_; ++j)
        if (t.function->HasStateHessianBlock(j))
          out.state_hessian.middleCols(j * n, n) += a * d.state_hessian.middleCols(j * n, n);
      if (m > 0) {
        out.cross_hessian += a * d.cross_hessian;
        out.control_hessian += a * d.control_hessian;
      }
      for (size_t p = 0; p < t.function_pairs.size(); ++p)
        out.pair_hessian.middleCols(t.function_pairs[p] * n, n) +=
            a * d.pair_hessian.middleCols(static_cast<Eigen::Index>(p) * n, n);
      for (size_t q = 0; q < t.function_blocks.size(); ++q)
        out.block_cross_hessian.middleCols(t.function_blocks[q] * m, m) +=
            a * d.block_cross_hessian.middleCols(static_cast<Eigen::Index>(q) * m, m);
    }
    if (r == 0.0) continue;
    for (int j : blocks_read)
      out.state_hessian.middleCols(j * n, n).noalias() +=
          r * d.state_gradient.col(j) * d.state_gradient.col(j).transpose();
    if (reads_u) {
      out.control_hessian.noalias() += r * d.control_gradient * d.control_gradient.transpose();
      if (!blocks_read.empty() && blocks_read.front() == 0)
        out.cross_hessian.noalias() += r * d.state_gradient.col(0) * d.control_gradient.transpose();
    }
    size_t p = 0;
    for (size_t x = 0; x < blocks_read.size(); ++x)
      for (size_t y = x + 1; y < blocks_read.size(); ++y, ++p)
        out.pair_hessian.middleCols(t.outer_pairs[p] * n, n).noalias() +=
            r * d.state_gradient.col(blocks_read[x]) *
            d.state_gradient.col(blocks_read[y]).transpose();
    if (reads_u) {
      size_t q = 0;
      for (int j : blocks_read)
        if (j >= 1)
          out.block_cross_hessian.middleCols(t.outer_blocks[q++] * m, m).noalias() +=
              r * d.state_gradient.col(j) * d.control_gradient.transpose();
    }
  }
}

}  // namespace ddpd
