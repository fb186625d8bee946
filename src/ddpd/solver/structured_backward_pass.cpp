// Structured delayed backward pass (eq:coeffdelay, eq:valueupdatedelay).
//
// The value expansion V' at time i+1 has blocks V'_j, V'_{jl}, j,l = 0..k. It is kept in one
// (k+1)n square buffer whose logical block j lives in physical slot (j + offset) mod (k+1).
// Going from i+1 to i, logical block j of Q (j < k) starts from V'_{j+1}: incrementing the
// offset relabels every block at once, no copy. The slot that held V'_0 becomes the new
// oldest block k, which has no V' term.
//
// Only the logical lower triangle is kept: block (j, l), j >= l, at physical (slot j, slot l),
// diagonal blocks in full. Relabelling keeps the order of j and l, so the kept set is the same
// before and after a shift: logical column l is physical column slot(l) from row slot(l) on,
// wrapping once at the end of the buffer. Logical column 0 is a whole physical column (so
// V'_{:,0} is read in one piece), and the new block k is a whole physical row (so clearing it
// is one row slab; the stale rest of its column is never read again). Nothing is mirrored.
//
// With A the active blocks of f and jac = [f_A f_u] (n x S, S = |A|n + m):
//   Y    = V'_{:,0} jac               ((k+1)n x S: every V'_{j0} f_l and V'_{j0} f_u)
//   Gram = jac^T V'_00 jac (+ V'_0 . f_zz for DDP)
// and then, in new logical indices, with [c] = 1 if c holds,
//   Q_jl += [l in A][j<k] V'_{j+1,0} f_l + [j in A][l<k] f_j^T V'_{0,l+1} + [j,l in A] Gram_jl
// i.e. one column slab and one row slab per active block (the rows of Y already sit in the
// relabelled slots), and the rank-2m value update V += K^T M + Q_wu K with M = Q_uu K + Q_uw
// (rank m where K^T M = 0: exact gain rows and mu = 0, control_step.hpp) on the kept blocks.
// Per step that is O(k n^2 S + k^2 n^2 m): inactive blocks cost nothing.

#include "ddpd/solver/backward_pass.hpp"
#include "ddpd/solver/control_step.hpp"
#include "ddpd/solver/small_product.hpp"

namespace ddpd {
namespace {

class StructuredBackwardPass final : public BackwardPass {
 public:
  StructuredBackwardPass(const Problem& problem, std::unique_ptr<ControlStep> control_step);
  bool ComputePolicy(const Trajectory& nominal, const std::vector<Matrix>& jacobians,
           const BackwardPassSettings& settings, Policy& policy,
           ExpectedReduction& expected) override;
  void Reset() override { control_step_->Reset(); }

 private:
  int slot(int j) const { return (j + offset_) % blocks_; }
  int logical(int physical) const { return (physical - offset_ + blocks_) % blocks_; }
  auto hess_block(int j, int l) { return hess_.block(slot(j) * n_, slot(l) * n_, n_, n_); }
  // Calls fn(first_slot, count) for the physical slots of logical blocks first..last: one
  // contiguous range, or two where the ring wraps.
  template <typename Fn>
  void ForSlots(int first, int last, Fn&& fn) const {
    const int begin = slot(first), count = last - first + 1;
    if (count <= 0) return;
    const int head = std::min(count, blocks_ - begin);
    fn(begin, head);
    if (count > head) fn(0, count - head);
  }
  void InitializeTerminal(const Trajectory& nominal);
  void ComputeY(const Matrix& jac, int column_slot);
  void ComputeGram(const Matrix& jac, int row_slot);
  void UpdateValueHessian(bool full);
  // The three s x m panels of update_: Q_wu, K^T, M^T (see UpdateValueHessian).
  auto q_wu() { return update_.leftCols(m_); }
  auto gains_t() { return update_.middleCols(m_, m_); }
  auto m_t() { return update_.rightCols(m_); }

  const Problem& problem_;
  const std::vector<int>& active_;
  int n_, m_, k_, blocks_, size_, stacked_;
  int offset_ = 0;
  std::unique_ptr<ModelScratch> scratch_;
  std::unique_ptr<ControlStep> control_step_;
  CostDerivatives cost_;
  Matrix hess_;      // V_{jl}, physical slots, logical lower triangle
  Vector grad_;      // V_j, physical slots
  Vector lambda_;    // V'_0
  Matrix y_;         // V'_{:,0} jac, physical rows
  Matrix gram_;      // jac^T V'_00 jac + contraction
  Matrix contraction_;
  Matrix jac_t_;     // jac^T, so that the short products with jac^T on the left vectorise
  Matrix jac_t_fu_;  // jac^T f_u, for state regularisation
  Vector q_u_;
  Matrix q_uu_, q_uu_reg_;
  Matrix q_wu_reg_;  // physical rows
  Vector d_, quu_d_plus_qu_;
  // [Q_wu  K^T  M^T], (k+1)n x 3m, physical rows, M = Q_uu K + Q_uw: the value update
  // [Q_wu K^T] [K^T M^T]^T reads two adjacent panel pairs, so nothing is transposed.
  Matrix update_;
};

StructuredBackwardPass::StructuredBackwardPass(const Problem& problem,
                                               std::unique_ptr<ControlStep> control_step)
    : problem_(problem),
      active_(problem.dynamics->active_blocks()),
      n_(problem.state_dim()),
      m_(problem.control_dim()),
      k_(problem.num_delays()),
      blocks_(k_ + 1),
      size_(blocks_ * n_),
      stacked_(problem.dynamics->stacked_dim()),
      scratch_(problem.dynamics->CreateScratch()),
      control_step_(std::move(control_step)),
      hess_(size_, size_),
      grad_(size_),
      lambda_(n_),
      y_(size_, stacked_),
      gram_(stacked_, stacked_),
      contraction_(stacked_, stacked_),
      jac_t_(stacked_, n_),
      jac_t_fu_(stacked_, m_),
      q_u_(m_),
      q_uu_(m_, m_),
      q_uu_reg_(m_, m_),
      q_wu_reg_(size_, m_),
      d_(m_),
      quu_d_plus_qu_(m_),
      update_(size_, 3 * m_) {
  cost_.Resize(n_, m_, blocks_);
}

void StructuredBackwardPass::InitializeTerminal(const Trajectory& nominal) {
  offset_ = 0;
  problem_.terminal_cost->Derivatives(nominal.window(problem_.horizon), Vector(), cost_);
  hess_.setZero();
  for (int j = 0; j < blocks_; ++j) {
    grad_.segment(slot(j) * n_, n_) = cost_.state_gradient.col(j);
    if (problem_.terminal_cost->HasStateHessianBlock(j))
      hess_block(j, j) = cost_.state_hessian.middleCols(j * n_, n_);
  }
}

// y_ = V'_{:,0} jac, V'_{:,0} being the whole physical column block column_slot. Its diagonal
// block is made exactly symmetric first: the updates write both of its triangles, in
// different rounding orders.
void StructuredBackwardPass::ComputeY(const Matrix& jac, int column_slot) {
  auto diagonal = hess_.block(column_slot * n_, column_slot * n_, n_, n_);
  for (int c = 1; c < n_; ++c)
    for (int r = 0; r < c; ++r) diagonal(r, c) = diagonal(c, r);
  const auto column = hess_.middleCols(column_slot * n_, n_);
  if (UseSmallProduct(n_)) {
    SetSmallProduct(ViewOf(y_), ViewOf(column), ViewOf(jac), size_, stacked_, n_);
  } else {
    y_.noalias() = column * jac;
  }
}

// gram_ = jac^T (V'_00 jac), symmetric: for short n a small product from jac^T; for long n (the RNN, n = 32) Eigen's blocked product on the lower triangle, since the
// plain dot products do not vectorise (no reassociation without -ffast-math).
void StructuredBackwardPass::ComputeGram(const Matrix& jac, int row_slot) {
  if (!UseSmallProduct(n_)) {
    gram_.triangularView<Eigen::Lower>() = jac.transpose() * y_.middleRows(row_slot * n_, n_);
    for (int b = 1; b < stacked_; ++b)
      for (int a = 0; a < b; ++a) gram_(a, b) = gram_(b, a);
    return;
  }
  jac_t_ = jac.transpose();
  const ConstColumnMajorView y0 = At(ViewOf(y_), row_slot * n_, 0);
  SetSmallProduct(ViewOf(gram_), ViewOf(jac_t_), y0, stacked_, stacked_, n_);
  for (int b = 1; b < stacked_; ++b)  // exactly symmetric
    for (int a = 0; a < b; ++a) gram_(a, b) = gram_(b, a);
}

// V_jl += K_j^T M_l + Q_ju K_l on the kept blocks, as one product of inner size 2m:
// [Q_wu K^T] [K^T M^T]^T. When full is false the caller knows K^T M = 0 (control_step.hpp),
// and the update is Q_wu K alone.
void StructuredBackwardPass::UpdateValueHessian(bool full) {
  if (full) {
    m_t() = q_wu();
    AddSmallProduct(ViewOf(m_t()), ViewOf(gains_t()), TransposeOf(ViewOf(q_uu_)), size_, m_, m_);
  }
  const Eigen::Index inner = full ? 2 * m_ : m_;
  const auto h = ViewOf(hess_);
  const ConstColumnMajorView u = ViewOf(update_);
  for (int column = 0; column < blocks_; ++column) {
    const Eigen::Index c0 = slot(column) * n_;
    const StridedView right = TransposeOf(At(u, c0, m_));
    ForSlots(column, k_, [&](int first, int count) {
      const Eigen::Index r0 = first * n_;
      AddSmallProduct(At(h, r0, c0), At(u, r0, 0), right, count * n_, n_, inner);
    });
  }
}

bool StructuredBackwardPass::ComputePolicy(const Trajectory& nominal, const std::vector<Matrix>& jacobians,
                                 const BackwardPassSettings& settings, Policy& policy,
                                 ExpectedReduction& expected) {
  const int num_active = static_cast<int>(active_.size());
  const int u_col = num_active * n_;  // where f_u starts in jac
  expected = ExpectedReduction();
  InitializeTerminal(nominal);

  for (int i = problem_.horizon - 1; i >= 0; --i) {
    const Matrix& jac = jacobians[i];
    const auto f_u = jac.rightCols(m_);
    const WindowView w = nominal.window(i);
    const auto u = nominal.controls.col(i);

    // Everything that reads V'_{:,0} first.
    const int old_zero = slot(0);
    lambda_ = grad_.segment(old_zero * n_, n_);
    ComputeY(jac, old_zero);
    ComputeGram(jac, old_zero);
    if (settings.method == Method::kDdp) {
      problem_.dynamics->HessianContraction(w, u, lambda_, contraction_, scratch_.get());
      gram_ += contraction_;
    }

    // Relabel: new logical j < k is old j + 1; new block k takes the slot of V'_0, and its
    // kept blocks (k, l) are the physical row of that slot.
    offset_ = (offset_ + 1) % blocks_;
    ZeroBlock(At(ViewOf(hess_), old_zero * n_, 0), n_, size_);
    ZeroBlock(At(ViewOf(y_), old_zero * n_, 0), n_, stacked_);
    grad_.segment(old_zero * n_, n_).setZero();

    problem_.stage_cost->Derivatives(w, u, cost_);

    // Q_j = L_j + f_j^T V'_0 + [j<k] V'_{j+1}   (the last term is already in place)
    ForSlots(0, k_, [&](int first, int count) {
      grad_.segment(first * n_, count * n_) +=
          Eigen::Map<const Vector>(cost_.state_gradient.data() + logical(first) * n_, count * n_);
    });
    for (int a = 0; a < num_active; ++a)
      grad_.segment(slot(active_[a]) * n_, n_).noalias() +=
          jac.middleCols(a * n_, n_).transpose().lazyProduct(lambda_);
    q_u_ = cost_.control_gradient;
    q_u_.noalias() += f_u.transpose().lazyProduct(lambda_);
    q_uu_ = cost_.control_hessian + gram_.bottomRightCorner(m_, m_);

    // Q_ju = L_ju + [j in A] (f_j^T V'_00 f_u + V'_0 . f_ju) + [j<k] V'_{j+1,0} f_u
    q_wu() = y_.rightCols(m_);
    for (int a = 0; a < num_active; ++a)
      q_wu().middleRows(slot(active_[a]) * n_, n_) += gram_.block(a * n_, u_col, n_, m_);
    q_wu().middleRows(slot(0) * n_, n_) += cost_.cross_hessian;

    // Q_jl on the kept blocks: the shifted V' is in place; add the slabs (column l from row l
    // on, row j up to column j), the active Gram blocks and L_jj. Row k of y_ is zero.
    const auto h = ViewOf(hess_);
    const ConstColumnMajorView y = ViewOf(y_);
    for (int a = 0; a < num_active; ++a) {
      const int j = active_[a];
      const int s = slot(j);
      ForSlots(j, k_, [&](int first, int count) {
        AddBlock(At(h, first * n_, s * n_), At(y, first * n_, a * n_), count * n_, n_);
      });
      ForSlots(0, std::min(j, k_ - 1), [&](int first, int count) {
        AddTransposedBlock(At(h, s * n_, first * n_), At(y, first * n_, a * n_), n_, count * n_);
      });
    }
    for (int a = 0; a < num_active; ++a)
      for (int b = 0; b < num_active; ++b)
        if (active_[a] >= active_[b])
          hess_block(active_[a], active_[b]) += gram_.block(a * n_, b * n_, n_, n_);
    for (int j = 0; j < blocks_; ++j)
      if (problem_.stage_cost->HasStateHessianBlock(j))
        AddBlock(At(h, slot(j) * n_, slot(j) * n_), At(ViewOf(cost_.state_hessian), 0, j * n_), n_, n_);

    // Regularise and factor.
    q_uu_reg_ = q_uu_;
    q_wu_reg_ = q_wu();
    if (settings.mu > 0 && settings.regularization == RegularizationType::kState) {
      // f_z^T f_u: the mu I on V'_00 (jac_t_ is current: ComputeGram set it for short n)
      if (UseSmallProduct(n_))
        SetSmallProduct(ViewOf(jac_t_fu_), ViewOf(jac_t_), At(ViewOf(jac), 0, u_col), stacked_, m_, n_);
      else
        jac_t_fu_.noalias() = jac.transpose() * f_u;
      q_uu_reg_ += settings.mu * jac_t_fu_.bottomRows(m_);
      for (int a = 0; a < num_active; ++a)
        q_wu_reg_.middleRows(slot(active_[a]) * n_, n_) += settings.mu * jac_t_fu_.middleRows(a * n_, n_);
    } else if (settings.mu > 0 && settings.regularization == RegularizationType::kControl) {
      q_uu_reg_.diagonal().array() += settings.mu;
    }
    // d and K^T = -Q~_wu Q~_uu^{-1} (one small product over the (k+1)n rows for the default step).
    control_step_->BeginStep(i, u);
    const ControlStepResult step = control_step_->Compute(q_uu_reg_, q_u_, q_wu_reg_, d_, gains_t());
    if (!step.defined) return false;

    expected.linear += d_.dot(q_u_);
    quu_d_plus_qu_.noalias() = q_uu_.lazyProduct(d_);
    expected.quadratic += 0.5 * d_.dot(quu_d_plus_qu_);
    quu_d_plus_qu_ += q_u_;

    // V_j = Q_j + K_j^T (Q_uu d + Q_u) + Q_ju d;  V_jl = Q_jl + K_j^T M_l + Q_ju K_l
    AddSmallProduct(ViewOf(grad_), ViewOf(gains_t()), ViewOf(quu_d_plus_qu_), size_, 1, m_);
    AddSmallProduct(ViewOf(grad_), ViewOf(q_wu()), ViewOf(d_), size_, 1, m_);
    // K^T M vanishes only if the step's gain rows are exact (control_step.hpp) and Q~ = Q;
    // mu > 0 is taken as "Q~ differs from Q" for every regularisation type (the solver never
    // sets mu > 0 with type none), which only ever keeps the always-valid full form.
    UpdateValueHessian(!(step.gain_rows_exact && settings.mu == 0));

    policy.feedforward.col(i) = d_;
    policy.control_gradient.col(i) = q_u_;
    ForSlots(0, k_, [&](int first, int count) {
      policy.gains[i].middleCols(logical(first) * n_, count * n_) =
          gains_t().middleRows(first * n_, count * n_).transpose();
    });
  }
  return true;
}

}  // namespace

std::unique_ptr<BackwardPass> MakeStructuredBackwardPass(const Problem& problem,
                                                         std::unique_ptr<ControlStep> control_step) {
  if (!control_step) control_step = MakeInverseControlStep(problem.control_dim());
  return std::make_unique<StructuredBackwardPass>(problem, std::move(control_step));
}

}  // namespace ddpd
