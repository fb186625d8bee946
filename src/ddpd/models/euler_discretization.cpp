// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/models/euler_discretization.hpp"

#include <stdexcept>

namespace ddpd {
namespace {

// Buffers for the continuous model's derivatives over (x, x_delayed, u).
struct EulerScratch final : ModelScratch {
  EulerScratch(int n, int m) : jacobian(n, 2 * n + m), hessian(2 * n + m, 2 * n + m) {}
  Matrix jacobian;
  Matrix hessian;
};

// The caller's scratch, or a temporary one (allocates) when none was given (delayed_dynamics.hpp).
EulerScratch& ScratchOf(ModelScratch* given, std::unique_ptr<ModelScratch>& fallback,
                        const EulerDiscretization& model) {
  if (given) return *static_cast<EulerScratch*>(given);
  fallback = model.CreateScratch();
  return *static_cast<EulerScratch*>(fallback.get());
}

}  // namespace

EulerDiscretization::EulerDiscretization(std::shared_ptr<const ContinuousDelayedModel> model,
                                         double dt, int num_delays)
    : model_(std::move(model)), dt_(dt), num_delays_(num_delays) {
  if (!model_ || !(dt > 0) || num_delays < 0)
    throw std::invalid_argument("EulerDiscretization: need a model, dt > 0, num_delays >= 0");
  active_.push_back(0);
  if (num_delays_ > 0 && model_->uses_delayed_state()) active_.push_back(num_delays_);
}

std::unique_ptr<ModelScratch> EulerDiscretization::CreateScratch() const {
  return std::make_unique<EulerScratch>(state_dim(), control_dim());
}

void EulerDiscretization::Next(const WindowView& w, ConstVectorRef u, VectorRef next,
                               ModelScratch*) const {
  model_->Rhs(w.block(0), w.block(num_delays_), u, next);
  next = w.block(0) + dt_ * next;
}

void EulerDiscretization::Jacobian(const WindowView& w, ConstVectorRef u, MatrixRef jacobian,
                                   ModelScratch* scratch) const {
  const int n = state_dim(), m = control_dim();
  std::unique_ptr<ModelScratch> fallback;
  Matrix& F = ScratchOf(scratch, fallback, *this).jacobian;
  model_->RhsJacobian(w.block(0), w.block(num_delays_), u, F);
  jacobian.leftCols(n) = dt_ * F.leftCols(n);
  jacobian.leftCols(n).diagonal().array() += 1.0;
  if (active_.size() == 2) {
    jacobian.middleCols(n, n) = dt_ * F.middleCols(n, n);
  } else {
    jacobian.leftCols(n) += dt_ * F.middleCols(n, n);  // k = 0 or no delayed argument
  }
  jacobian.rightCols(m) = dt_ * F.rightCols(m);
}

void EulerDiscretization::HessianContraction(const WindowView& w, ConstVectorRef u,
                                             ConstVectorRef lambda, MatrixRef hessian,
                                             ModelScratch* scratch) const {
  const int n = state_dim(), m = control_dim();
  std::unique_ptr<ModelScratch> fallback;
  Matrix& H = ScratchOf(scratch, fallback, *this).hessian;
  model_->RhsHessianContraction(w.block(0), w.block(num_delays_), u, lambda, H);
  if (active_.size() == 2) {
    hessian = dt_ * H;
    return;
  }
  // One state argument: y = (x, x, u) = P z with z = (x, u); the Hessian in z is P^T H P.
  const auto xx =
      H.topLeftCorner(n, n) + H.block(0, n, n, n) + H.block(n, 0, n, n) + H.block(n, n, n, n);
  const auto xu = H.block(0, 2 * n, n, m) + H.block(n, 2 * n, n, m);
  hessian.topLeftCorner(n, n) = dt_ * xx;
  hessian.topRightCorner(n, m) = dt_ * xu;
  hessian.bottomLeftCorner(m, n) = dt_ * xu.transpose();
  hessian.bottomRightCorner(m, m) = dt_ * H.bottomRightCorner(m, m);
}

}  // namespace ddpd
