// Structured delayed backward pass (eq:coeffdelay, eq:valueupdatedelay).
//
// The value expansion V' at time i+1 has blocks V'_j, V'_{jl}, j,l = 0..k. It is kept in one
// (k+1)n square buffer whose logical block j lives in physical slot (j + offset) mod (k+1).
// Going from i+1 to i, logical block j of Q (j < k) starts from V'_{j+1}: incrementing the
// offset relabels every block at once, no copy. The slot that held V'_0 becomes the new
// oldest block k, which has no V' term; it is cleared after V'_0 has been read.
//
// With A the active blocks of f and jac = [f_A f_u] (n x S, S = |A|n + m):
//   Y    = V'_{:,0} jac               ((k+1)n x S: every V'_{j0} f_l and V'_{j0} f_u)
//   Gram = jac^T V'_00 jac (+ V'_0 . f_zz for DDP)
// and then, in new logical indices, with [c] = 1 if c holds,
//   Q_jl += [l in A][j<k] V'_{j+1,0} f_l + [j in A][l<k] f_j^T V'_{0,l+1} + [j,l in A] Gram_jl
// i.e. one column slab and one row slab per active block (the rows of Y already sit in the
// relabelled slots), and the rank-2m value update V += K^T M + Q_wu K with M = Q_uu K + Q_uw
// (rank m when mu = 0, where M = 0), computed on the lower triangle and mirrored.
// Per step that is O(k n^2 S + k^2 n^2 m): inactive blocks cost nothing.

#include <Eigen/Cholesky>

#include "ddpd/solver/backward_pass.hpp"

namespace ddpd {
namespace {

// dst = a * b. Blocked GEMM pays only for long inner dimensions: with n, m ~ 2..4 its packing
// costs more than the arithmetic (measured with callgrind on the paper CSTR), so short
// products are evaluated coefficient-wise.
template <typename Dst, typename A, typename B>
void SetProduct(Dst&& dst, const A& a, const B& b) {
  if (a.cols() <= 8)
    dst.noalias() = a.lazyProduct(b);
  else
    dst.noalias() = a * b;
}

class StructuredBackwardPass final : public BackwardPass {
 public:
  explicit StructuredBackwardPass(const Problem& problem);
  bool Run(const Trajectory& nominal, const std::vector<Matrix>& jacobians,
           const BackwardPassSettings& settings, Policy& policy,
           ExpectedReduction& expected) override;

 private:
  int slot(int j) const { return (j + offset_) % blocks_; }
  auto hess_block(int j, int l) { return hess_.block(slot(j) * n_, slot(l) * n_, n_, n_); }
  auto grad_block(int j) { return grad_.segment(slot(j) * n_, n_); }
  void InitializeTerminal(const Trajectory& nominal);
  void MirrorLowerTriangle();
  void AddToLowerTriangle(const Matrix& left, const Matrix& right);

  const Problem& problem_;
  const std::vector<int>& active_;
  int n_, m_, k_, blocks_, stacked_;
  int offset_ = 0;
  std::unique_ptr<ModelScratch> scratch_;
  CostDerivatives cost_;
  Matrix hess_;      // V_{jl}, physical slots
  Vector grad_;      // V_j, physical slots
  Vector lambda_;    // V'_0
  Matrix y_;         // V'_{:,0} jac, physical rows
  Matrix gram_;      // jac^T V'_00 jac + contraction
  Matrix contraction_;
  Matrix jac_t_fu_;  // jac^T f_u, for state regularisation
  Vector q_u_;
  Matrix q_uu_, q_uu_reg_;
  Matrix q_wu_, q_wu_reg_;  // physical rows
  Eigen::LLT<Matrix> llt_;
  Matrix q_uu_inverse_;
  Vector d_, quu_d_plus_qu_;
  Matrix gains_;  // m x (k+1)n, physical columns
  Matrix update_left_;   // [K^T  Q_wu], (k+1)n x 2m
  Matrix update_right_;  // [Q_uu K + Q_uw; K], 2m x (k+1)n
};

StructuredBackwardPass::StructuredBackwardPass(const Problem& problem)
    : problem_(problem),
      active_(problem.dynamics->active_blocks()),
      n_(problem.state_dim()),
      m_(problem.control_dim()),
      k_(problem.num_delays()),
      blocks_(k_ + 1),
      stacked_(problem.dynamics->stacked_dim()),
      scratch_(problem.dynamics->CreateScratch()),
      hess_(blocks_ * n_, blocks_ * n_),
      grad_(blocks_ * n_),
      lambda_(n_),
      y_(blocks_ * n_, stacked_),
      gram_(stacked_, stacked_),
      contraction_(stacked_, stacked_),
      jac_t_fu_(stacked_, m_),
      q_u_(m_),
      q_uu_(m_, m_),
      q_uu_reg_(m_, m_),
      q_wu_(blocks_ * n_, m_),
      q_wu_reg_(blocks_ * n_, m_),
      llt_(m_),
      q_uu_inverse_(m_, m_),
      d_(m_),
      quu_d_plus_qu_(m_),
      gains_(m_, blocks_ * n_),
      update_left_(blocks_ * n_, 2 * m_),
      update_right_(2 * m_, blocks_ * n_) {
  cost_.Resize(n_, m_, blocks_);
}

void StructuredBackwardPass::InitializeTerminal(const Trajectory& nominal) {
  offset_ = 0;
  problem_.terminal_cost->Derivatives(nominal.window(problem_.horizon), Vector(), cost_);
  hess_.setZero();
  for (int j = 0; j < blocks_; ++j) {
    grad_block(j) = cost_.state_gradient.col(j);
    if (problem_.terminal_cost->HasStateHessianBlock(j))
      hess_block(j, j) = cost_.state_hessian.middleCols(j * n_, n_);
  }
}

// h += left * right on and below the diagonal of the size x size column-major h; left is
// size x R, right R x size (both column-major). R is a compile-time constant so that the
// row loop vectorises with every entry of h read and written once (R = 0: runtime r).
template <int R>
void LowerTriangleUpdate(double* h, Eigen::Index size, const double* left, const double* right,
                         Eigen::Index r_runtime) {
  const Eigen::Index r = R > 0 ? R : r_runtime;
  for (Eigen::Index c = 0; c < size; ++c) {
    double* column = h + c * size;
    const double* coefficients = right + c * r;
    for (Eigen::Index row = c; row < size; ++row) {
      double sum = column[row];
      for (Eigen::Index p = 0; p < r; ++p) sum += left[p * size + row] * coefficients[p];
      column[row] = sum;
    }
  }
}

// hess_ += left * right on and below the diagonal; left (k+1)n x r, right r x (k+1)n.
void StructuredBackwardPass::AddToLowerTriangle(const Matrix& left, const Matrix& right) {
  const Eigen::Index size = hess_.rows(), r = left.cols();
  switch (r) {
    case 1: return LowerTriangleUpdate<1>(hess_.data(), size, left.data(), right.data(), r);
    case 2: return LowerTriangleUpdate<2>(hess_.data(), size, left.data(), right.data(), r);
    case 4: return LowerTriangleUpdate<4>(hess_.data(), size, left.data(), right.data(), r);
    default: return LowerTriangleUpdate<0>(hess_.data(), size, left.data(), right.data(), r);
  }
}

// The value update writes only the lower triangle; the slabs above need whole columns.
void StructuredBackwardPass::MirrorLowerTriangle() {
  const Eigen::Index size = hess_.rows();
  for (Eigen::Index c = 1; c < size; ++c) hess_.col(c).head(c) = hess_.row(c).head(c).transpose();
}

bool StructuredBackwardPass::Run(const Trajectory& nominal, const std::vector<Matrix>& jacobians,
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
    SetProduct(y_, hess_.middleCols(old_zero * n_, n_), jac);
    SetProduct(gram_, jac.transpose(), y_.middleRows(old_zero * n_, n_));
    if (settings.method == Method::kDdp) {
      problem_.dynamics->HessianContraction(w, u, lambda_, contraction_, scratch_.get());
      gram_ += contraction_;
    }

    // Relabel: new logical j < k is old j + 1; new block k takes the slot of V'_0.
    offset_ = (offset_ + 1) % blocks_;
    hess_.middleRows(old_zero * n_, n_).setZero();
    hess_.middleCols(old_zero * n_, n_).setZero();
    y_.middleRows(old_zero * n_, n_).setZero();
    grad_.segment(old_zero * n_, n_).setZero();

    problem_.stage_cost->Derivatives(w, u, cost_);

    // Q_j = L_j + f_j^T V'_0 + [j<k] V'_{j+1}   (the last term is already in place)
    for (int j = 0; j < blocks_; ++j) grad_block(j) += cost_.state_gradient.col(j);
    for (int a = 0; a < num_active; ++a)
      grad_block(active_[a]).noalias() += jac.middleCols(a * n_, n_).transpose() * lambda_;
    q_u_ = cost_.control_gradient;
    q_u_.noalias() += f_u.transpose() * lambda_;
    q_uu_ = cost_.control_hessian + gram_.bottomRightCorner(m_, m_);

    // Q_ju = L_ju + [j in A] (f_j^T V'_00 f_u + V'_0 . f_ju) + [j<k] V'_{j+1,0} f_u
    q_wu_ = y_.rightCols(m_);
    for (int a = 0; a < num_active; ++a)
      q_wu_.middleRows(slot(active_[a]) * n_, n_) += gram_.block(a * n_, u_col, n_, m_);
    q_wu_.middleRows(slot(0) * n_, n_) += cost_.cross_hessian;

    // Q_jl: the shifted V' is in place; add the slabs, the active Gram blocks, L_jj.
    for (int a = 0; a < num_active; ++a) {
      const int l = slot(active_[a]);
      hess_.middleCols(l * n_, n_) += y_.middleCols(a * n_, n_);
      hess_.middleRows(l * n_, n_) += y_.middleCols(a * n_, n_).transpose();
    }
    for (int a = 0; a < num_active; ++a)
      for (int b = 0; b < num_active; ++b)
        hess_block(active_[a], active_[b]) += gram_.block(a * n_, b * n_, n_, n_);
    for (int j = 0; j < blocks_; ++j)
      if (problem_.stage_cost->HasStateHessianBlock(j))
        hess_block(j, j) += cost_.state_hessian.middleCols(j * n_, n_);

    // Regularise and factor.
    q_uu_reg_ = q_uu_;
    q_wu_reg_ = q_wu_;
    if (settings.mu > 0 && settings.regularization == RegularizationType::kState) {
      jac_t_fu_.noalias() = jac.transpose() * f_u;  // f_z^T f_u: the mu I on V'_00
      q_uu_reg_ += settings.mu * jac_t_fu_.bottomRows(m_);
      for (int a = 0; a < num_active; ++a)
        q_wu_reg_.middleRows(slot(active_[a]) * n_, n_) += settings.mu * jac_t_fu_.middleRows(a * n_, n_);
    } else if (settings.mu > 0 && settings.regularization == RegularizationType::kControl) {
      q_uu_reg_.diagonal().array() += settings.mu;
    }
    if (!q_uu_reg_.allFinite()) return false;
    llt_.compute(q_uu_reg_);
    if (llt_.info() != Eigen::Success) return false;

    // m is small: one m x m inverse from the factor, then products, is cheaper than
    // triangular solves with (k+1)n right-hand sides.
    q_uu_inverse_.setIdentity();
    llt_.solveInPlace(q_uu_inverse_);
    q_uu_inverse_ = -q_uu_inverse_;  // d and K both carry the minus sign
    d_.noalias() = q_uu_inverse_ * q_u_;  // (a negated operand would be a heap temporary)
    SetProduct(gains_, q_uu_inverse_, q_wu_reg_.transpose());

    expected.linear += d_.dot(q_u_);
    quu_d_plus_qu_.noalias() = q_uu_ * d_;
    expected.quadratic += 0.5 * d_.dot(quu_d_plus_qu_);
    quu_d_plus_qu_ += q_u_;

    // V_j = Q_j + K_j^T (Q_uu d + Q_u) + Q_ju d;  V_jl = Q_jl + K_j^T M_l + Q_ju K_l
    grad_.noalias() += gains_.transpose() * quu_d_plus_qu_;
    grad_.noalias() += q_wu_ * d_;
    // One product of inner size 2m over the lower triangle: [K^T  Q_wu] [M; K]. Without
    // regularisation K = -Q_uu^{-1} Q_uw makes M = 0, and the update is Q_wu K alone.
    if (settings.mu > 0) {
      update_left_.leftCols(m_) = gains_.transpose();
      update_left_.rightCols(m_) = q_wu_;
      SetProduct(update_right_.topRows(m_), q_uu_, gains_);
      update_right_.topRows(m_) += q_wu_.transpose();
      update_right_.bottomRows(m_) = gains_;
      AddToLowerTriangle(update_left_, update_right_);
    } else {
      AddToLowerTriangle(q_wu_, gains_);
    }
    MirrorLowerTriangle();

    policy.feedforward.col(i) = d_;
    for (int j = 0; j < blocks_; ++j)
      policy.gains[i].middleCols(j * n_, n_) = gains_.middleCols(slot(j) * n_, n_);
  }
  return true;
}

}  // namespace

std::unique_ptr<BackwardPass> MakeStructuredBackwardPass(const Problem& problem) {
  return std::make_unique<StructuredBackwardPass>(problem);
}

}  // namespace ddpd
