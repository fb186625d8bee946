#include "ddpd/solver/control_step.hpp"

#include <Eigen/Cholesky>

#include "ddpd/solver/small_product.hpp"
#include "ddpd/solver/small_spd_inverse.hpp"

namespace ddpd {
namespace {

class InverseControlStep final : public ControlStep {
 public:
  explicit InverseControlStep(int m) : factor_(m, m), inverse_(m, m) {}

  ControlStepResult Compute(const Matrix& q_uu_reg, const Vector& q_u, const Matrix& q_wu_reg,
                            Vector& d, MatrixRef gains_t) override {
    if (!q_uu_reg.allFinite() || !InvertSymmetricPositiveDefinite(q_uu_reg, factor_, inverse_))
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

std::unique_ptr<ControlStep> MakeInverseControlStep(int m) {
  return std::make_unique<InverseControlStep>(m);
}

std::unique_ptr<ControlStep> MakeLltControlStep(int m, int s) {
  return std::make_unique<LltControlStep>(m, s);
}

}  // namespace ddpd
