// SPDX-License-Identifier: BSD-3-Clause
// Dense augmented-state DDP: classic DDP on w = (x_i, ..., x_{i-k}) with the shift dynamics
//   F(w, u) = (f(w, u), x_i, ..., x_{i-k+1}),   F_w = [f_0 ... f_k; I 0 ...; ...; 0 .. I 0].
// Every matrix is formed in full, O((k n)^3) per step. It shares nothing with the structured
// recursion except the model, the cost and the value-update formulas of docs/algorithm.md,
// which makes it the reference the structured pass is tested against and the speed baseline.

#include "ddpd/solver/backward_pass.hpp"
#include "ddpd/solver/control_step.hpp"
#include "ddpd/solver/workspace_size.hpp"

namespace ddpd {
namespace {

class DenseBackwardPass final : public BackwardPass {
 public:
  DenseBackwardPass(const Problem& problem, std::unique_ptr<ControlStep> control_step);
  bool ComputePolicy(const Trajectory& nominal, const std::vector<Matrix>& jacobians,
                     const BackwardPassSettings& settings, Policy& policy,
                     ExpectedReduction& expected) override;
  void Reset() override { control_step_->Reset(); }

 private:
  void AugmentedCost(const WindowCost& cost, const WindowView& w, ConstVectorRef u,
                     CostScratch* scratch);
  void AugmentedDynamics(const Matrix& jac);

  const Problem& problem_;
  int n_, m_, k_, size_;
  std::unique_ptr<ModelScratch> scratch_;
  CostScratches cost_scratch_;
  std::unique_ptr<ControlStep> control_step_;
  CostDerivatives cost_;
  Vector l_w_, l_u_;
  Matrix l_ww_, l_wu_, l_uu_;
  Matrix f_w_, f_u_;
  Vector v_w_;
  Matrix v_ww_;
  Vector q_w_, q_u_;
  Matrix q_ww_, q_uw_, q_uu_, q_uu_reg_, q_uw_reg_, q_wu_reg_;
  Matrix v_f_w_, v_f_u_;
  Matrix contraction_;
  Vector d_;
  Matrix gains_, gains_t_;                       // K and K^T
  Eigen::SelfAdjointEigenSolver<Matrix> eigen_;  // for settings.q_uu_condition
};

DenseBackwardPass::DenseBackwardPass(const Problem& problem,
                                     std::unique_ptr<ControlStep> control_step)
    : problem_(problem),
      n_(problem.state_dim()),
      m_(problem.control_dim()),
      k_(problem.num_delays()),
      size_((k_ + 1) * n_),
      scratch_(problem.dynamics->CreateScratch()),
      cost_scratch_(problem),
      control_step_(std::move(control_step)),
      l_w_(size_),
      l_u_(m_),
      l_ww_(size_, size_),
      l_wu_(size_, m_),
      l_uu_(m_, m_),
      f_w_(size_, size_),
      f_u_(size_, m_),
      v_w_(size_),
      v_ww_(size_, size_),
      q_w_(size_),
      q_u_(m_),
      q_ww_(size_, size_),
      q_uw_(m_, size_),
      q_uu_(m_, m_),
      q_uu_reg_(m_, m_),
      q_uw_reg_(m_, size_),
      q_wu_reg_(size_, m_),
      v_f_w_(size_, size_),
      v_f_u_(size_, m_),
      contraction_(problem.dynamics->stacked_dim(), problem.dynamics->stacked_dim()),
      d_(m_),
      gains_(m_, size_),
      gains_t_(size_, m_),
      eigen_(m_) {
  cost_.Resize(n_, m_, k_ + 1);
  cost_.FitCoupling(n_, m_, problem.stage_cost->coupling());
  cost_.FitCoupling(n_, m_, problem.terminal_cost->coupling());
}

}  // namespace

// The constructor's buffers above: five s x s, eight s x m (or m x s), three m x m, three of s
// and three of m, the contraction S x S, the eigen solver's m x m and three m; and the cost
// derivatives.
WorkspaceSize DenseBackwardPassWorkspace(const SolverDimensions& d) {
  const double s = d.window(), m = d.m, S = d.stacked();
  return WorkspaceSize{5 * s * s + 8 * s * m + 4 * m * m + 3 * s + 6 * m + S * S, 0, 27} +
         CostDerivativesWorkspace(d);
}

namespace {

void DenseBackwardPass::AugmentedCost(const WindowCost& cost, const WindowView& w, ConstVectorRef u,
                                      CostScratch* scratch) {
  cost.Derivatives(w, u, cost_, scratch);
  l_ww_.setZero();
  for (int j = 0; j <= k_; ++j) {
    l_w_.segment(j * n_, n_) = cost_.state_gradient.col(j);
    if (cost.HasStateHessianBlock(j))
      l_ww_.block(j * n_, j * n_, n_, n_) = cost_.state_hessian.middleCols(j * n_, n_);
  }
  l_wu_.setZero();
  l_wu_.topRows(n_) = cost_.cross_hessian;
  // The cross-block terms of a cost that couples lags, mirrored into the full matrix.
  const CostCoupling& coupling = cost.coupling();
  for (size_t p = 0; p < coupling.state_pairs.size(); ++p) {
    const auto [j, l] = coupling.state_pairs[p];
    const auto block = cost_.pair_hessian.middleCols(static_cast<Eigen::Index>(p) * n_, n_);
    l_ww_.block(j * n_, l * n_, n_, n_) = block;
    l_ww_.block(l * n_, j * n_, n_, n_) = block.transpose();
  }
  for (size_t q = 0; q < coupling.control_blocks.size(); ++q)
    l_wu_.middleRows(coupling.control_blocks[q] * n_, n_) =
        cost_.block_cross_hessian.middleCols(static_cast<Eigen::Index>(q) * m_, m_);
  l_u_ = cost_.control_gradient;
  l_uu_ = cost_.control_hessian;
}

void DenseBackwardPass::AugmentedDynamics(const Matrix& jac) {
  const auto& active = problem_.dynamics->active_blocks();
  f_w_.setZero();
  for (size_t a = 0; a < active.size(); ++a)
    f_w_.block(0, active[a] * n_, n_, n_) = jac.middleCols(static_cast<Eigen::Index>(a) * n_, n_);
  for (int p = 1; p <= k_; ++p) f_w_.block(p * n_, (p - 1) * n_, n_, n_).setIdentity();
  f_u_.setZero();
  f_u_.topRows(n_) = jac.rightCols(m_);
}

bool DenseBackwardPass::ComputePolicy(const Trajectory& nominal,
                                      const std::vector<Matrix>& jacobians,
                                      const BackwardPassSettings& settings, Policy& policy,
                                      ExpectedReduction& expected) {
  const auto& active = problem_.dynamics->active_blocks();
  const int num_active = static_cast<int>(active.size());
  expected = ExpectedReduction();
  if (settings.q_uu_condition) *settings.q_uu_condition = 0;
  AugmentedCost(*problem_.terminal_cost, nominal.window(problem_.horizon), Vector(),
                cost_scratch_.terminal.get());
  v_w_ = l_w_;
  v_ww_ = l_ww_;

  for (int i = problem_.horizon - 1; i >= 0; --i) {
    const WindowView w = nominal.window(i);
    const auto u = nominal.controls.col(i);
    AugmentedCost(*problem_.stage_cost, w, u, cost_scratch_.stage.get());
    AugmentedDynamics(jacobians[i]);

    q_w_ = l_w_;
    q_w_.noalias() += f_w_.transpose() * v_w_;
    q_u_ = l_u_;
    q_u_.noalias() += f_u_.transpose() * v_w_;
    v_f_w_.noalias() = v_ww_ * f_w_;
    v_f_u_.noalias() = v_ww_ * f_u_;
    q_ww_ = l_ww_;
    q_ww_.noalias() += f_w_.transpose() * v_f_w_;
    q_uw_ = l_wu_.transpose();
    q_uw_.noalias() += f_u_.transpose() * v_f_w_;
    q_uu_ = l_uu_;
    q_uu_.noalias() += f_u_.transpose() * v_f_u_;

    if (settings.method == Method::kDdp) {
      problem_.dynamics->HessianContraction(w, u, v_w_.head(n_), contraction_, scratch_.get());
      const int uc = num_active * n_;
      for (int a = 0; a < num_active; ++a) {
        for (int b = 0; b < num_active; ++b)
          q_ww_.block(active[a] * n_, active[b] * n_, n_, n_) +=
              contraction_.block(a * n_, b * n_, n_, n_);
        q_uw_.middleCols(active[a] * n_, n_) += contraction_.block(uc, a * n_, m_, n_);
      }
      q_uu_ += contraction_.bottomRightCorner(m_, m_);
    }

    q_uu_reg_ = q_uu_;
    q_uw_reg_ = q_uw_;
    if (settings.mu > 0 && settings.regularization == RegularizationType::kState) {
      // V'_ww + mu I on the whole augmented next state.
      q_uu_reg_.noalias() += settings.mu * (f_u_.transpose() * f_u_);
      q_uw_reg_.noalias() += settings.mu * (f_u_.transpose() * f_w_);
    } else if (settings.mu > 0 && settings.regularization == RegularizationType::kControl) {
      q_uu_reg_.diagonal().array() += settings.mu;
    }
    q_wu_reg_ = q_uw_reg_.transpose();
    control_step_->BeginStep(i, u);
    if (!control_step_->Compute(q_uu_reg_, q_u_, q_wu_reg_, d_, gains_t_).defined) return false;
    if (settings.q_uu_condition)
      *settings.q_uu_condition =
          std::max(*settings.q_uu_condition, ConditionNumber(q_uu_reg_, eigen_));
    gains_ = gains_t_.transpose();

    expected.linear += d_.dot(q_u_);
    expected.quadratic += 0.5 * d_.dot(q_uu_ * d_);

    // V = Q_w + K^T Q_uu d + K^T Q_u + Q_uw^T d
    v_w_ = q_w_;
    v_w_.noalias() += gains_.transpose() * (q_uu_ * d_);
    v_w_.noalias() += gains_.transpose() * q_u_;
    v_w_.noalias() += q_uw_.transpose() * d_;
    // V_ww = Q_ww + K^T Q_uu K + K^T Q_uw + Q_uw^T K: the full form, valid for any gains (it
    // does not take the K^T M = 0 shortcut of control_step.hpp).
    v_ww_ = q_ww_;
    v_ww_.noalias() += gains_.transpose() * (q_uu_ * gains_);
    v_ww_.noalias() += gains_.transpose() * q_uw_;
    v_ww_.noalias() += q_uw_.transpose() * gains_;
    v_ww_ = (0.5 * (v_ww_ + v_ww_.transpose())).eval();

    policy.feedforward.col(i) = d_;
    policy.control_gradient.col(i) = q_u_;
    policy.gains[i] = gains_;
  }
  return true;
}

}  // namespace

std::unique_ptr<BackwardPass> MakeDenseBackwardPass(const Problem& problem,
                                                    std::unique_ptr<ControlStep> control_step) {
  if (!control_step)
    control_step =
        MakeLltControlStep(problem.control_dim(), (problem.num_delays() + 1) * problem.state_dim());
  return std::make_unique<DenseBackwardPass>(problem, std::move(control_step));
}

}  // namespace ddpd
