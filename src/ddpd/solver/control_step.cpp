// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/solver/control_step.hpp"

#include <Eigen/Cholesky>
#include <cmath>

#include "ddpd/solver/small_cholesky.hpp"
#include "ddpd/solver/small_product.hpp"
#include "ddpd/solver/workspace_size.hpp"

namespace ddpd {
namespace {

class InverseControlStep final : public ControlStep {
 public:
  explicit InverseControlStep(int m) : factor_(m, m), inverse_(m, m) {}

  ControlStepResult Compute(const Matrix& q_uu_reg, const Vector& q_u, const Matrix& q_wu_reg,
                            Vector& d, MatrixRef gains_t) override {
    if (!q_uu_reg.allFinite() || !InvertSmallSpd(q_uu_reg.rows(), q_uu_reg, factor_, inverse_))
      return {};
    inverse_ = -inverse_;  // d and K both carry the minus sign
    d.noalias() = inverse_.lazyProduct(q_u);
    SetSmallProduct(ViewOf(gains_t), ViewOf(q_wu_reg), ViewOf(inverse_), q_wu_reg.rows(),
                    q_u.size(), q_u.size());
    return {true, true};
  }

 private:
  Matrix factor_, inverse_;
};

// The same step for a compile-time m (1 or 2, the shipped problems'), on raw storage: for
// m x m blocks Eigen's run-time-size expressions and the kernel call cost more than the
// arithmetic. The same operations in the same order as InverseControlStep: the factor and
// inverse of small_cholesky.hpp, d_i = sum_p inv(i, p) q_u(p) from its first term, and every
// gain entry summed from 0 over p = 0..m-1 (as SetSmallProduct).
template <int M>
class FixedInverseControlStep final : public ControlStep {
 public:
  ControlStepResult Compute(const Matrix& q_uu_reg, const Vector& q_u, const Matrix& q_wu_reg,
                            Vector& d, MatrixRef gains_t) override {
    const double* a = q_uu_reg.data();
    for (int e = 0; e < M * M; ++e)
      if (!std::isfinite(a[e])) return {};
    Eigen::Matrix<double, M, M> factor, inverse;
    if (!InvertSmallSpd(M, Eigen::Map<const Eigen::Matrix<double, M, M>>(a), factor, inverse))
      return {};
    for (int c = 0; c < M; ++c)
      for (int i = 0; i < M; ++i) inverse(i, c) = -inverse(i, c);  // d and K carry the minus
    for (int i = 0; i < M; ++i) {
      double sum = inverse(i, 0) * q_u[0];
      for (int p = 1; p < M; ++p) sum += inverse(i, p) * q_u[p];
      d[i] = sum;
    }
    const Eigen::Index rows = q_wu_reg.rows(), q_stride = q_wu_reg.outerStride();
    const Eigen::Index g_stride = gains_t.outerStride();
    const double* __restrict q = q_wu_reg.data();
    double* __restrict g = gains_t.data();
    for (int c = 0; c < M; ++c)
      for (Eigen::Index r = 0; r < rows; ++r) {
        double sum = 0.0;
        for (int p = 0; p < M; ++p) sum += q[r + p * q_stride] * inverse(p, c);
        g[r + c * g_stride] = sum;
      }
    return {true, true};
  }
};

class LltControlStep final : public ControlStep {
 public:
  LltControlStep(int m, int s) : llt_(m), gains_(m, s) {}

  ControlStepResult Compute(const Matrix& q_uu_reg, const Vector& q_u, const Matrix& q_wu_reg,
                            Vector& d, MatrixRef gains_t) override {
    if (!q_uu_reg.allFinite()) return {};
    llt_.compute(q_uu_reg);
    if (llt_.info() != Eigen::Success) return {};
    d = -q_u;
    llt_.solveInPlace(d);
    gains_ = -q_wu_reg.transpose();
    llt_.solveInPlace(gains_);
    gains_t = gains_.transpose();
    return {true, true};
  }

 private:
  Eigen::LLT<Matrix> llt_;
  Matrix gains_;  // K, m x s
};

}  // namespace

// The fixed-m steps keep their factor and inverse on the stack.
WorkspaceSize InverseControlStepWorkspace(const SolverDimensions& d) {
  if (d.m <= 2) return {};
  return {2 * d.m * d.m, 0, 2};
}

// The LLT's factor and K.
WorkspaceSize LltControlStepWorkspace(const SolverDimensions& d) {
  return {d.m * d.m + d.m * d.window(), 0, 2};
}

std::unique_ptr<ControlStep> MakeInverseControlStep(int m) {
  if (m == 1) return std::make_unique<FixedInverseControlStep<1>>();
  if (m == 2) return std::make_unique<FixedInverseControlStep<2>>();
  return std::make_unique<InverseControlStep>(m);
}

std::unique_ptr<ControlStep> MakeLltControlStep(int m, int s) {
  return std::make_unique<LltControlStep>(m, s);
}

}  // namespace ddpd
