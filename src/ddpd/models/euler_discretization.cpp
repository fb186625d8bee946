// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/models/euler_discretization.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "ddpd/core/delay_steps.hpp"

namespace ddpd {
namespace {

// Buffers for the continuous model's derivatives over (x, x_delayed, u).
struct EulerScratch final : ModelScratch {
  EulerScratch(int n, int m) : jacobian(n, 2 * n + m), hessian(2 * n + m, 2 * n + m), delayed(n) {}
  Matrix jacobian;
  Matrix hessian;
  Vector delayed;  // x(t_i - tau) interpolated (fractional delays)
};

// The caller's scratch, or a temporary one (allocates) when none was given (delayed_dynamics.hpp).
EulerScratch& ScratchOf(ModelScratch* given, std::unique_ptr<ModelScratch>& fallback,
                        const EulerDiscretization& model) {
  if (given) return *static_cast<EulerScratch*>(given);
  fallback = model.CreateScratch();
  return *static_cast<EulerScratch*>(fallback.get());
}

// x(t_i - tau) = sum_j c_j x_{i - lag_j}, into scratch storage (the hot loop allocates nothing).
void Interpolate(const DelayStencil& stencil, const WindowView& w, Vector& delayed) {
  delayed.setZero();
  for (size_t j = 0; j < stencil.lags.size(); ++j)
    delayed += stencil.weights[j] * w.block(stencil.lags[j]);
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

EulerDiscretization::EulerDiscretization(std::shared_ptr<const ContinuousDelayedModel> model,
                                         double dt, double delay_steps,
                                         DelayInterpolation interpolation)
    : model_(std::move(model)), dt_(dt), num_delays_(0) {
  if (!model_ || !(dt > 0) || !std::isfinite(delay_steps) || delay_steps < 0)
    throw std::invalid_argument("EulerDiscretization: need a model, dt > 0, delay_steps >= 0");
  if (const auto whole = WholeDelaySteps(delay_steps)) {
    *this = EulerDiscretization(model_, dt, static_cast<int>(*whole));
    return;
  }
  stencil_ = FractionalDelayStencil(delay_steps, interpolation);
  num_delays_ = stencil_.window;
  active_.push_back(0);
  if (model_->uses_delayed_state())
    for (const int lag : stencil_.lags)
      if (lag != 0) active_.push_back(lag);  // ascending: the stencil's lags are
  for (const int block : active_) {
    const auto at = std::find(stencil_.lags.begin(), stencil_.lags.end(), block);
    delayed_weights_.push_back(
        at == stencil_.lags.end() ? 0.0 : stencil_.weights[at - stencil_.lags.begin()]);
  }
}

std::unique_ptr<ModelScratch> EulerDiscretization::CreateScratch() const {
  return std::make_unique<EulerScratch>(state_dim(), control_dim());
}

void EulerDiscretization::Next(const WindowView& w, ConstVectorRef u, VectorRef next,
                               ModelScratch* scratch) const {
  if (fractional()) {
    std::unique_ptr<ModelScratch> fallback;
    Vector& delayed = ScratchOf(scratch, fallback, *this).delayed;
    Interpolate(stencil_, w, delayed);
    model_->Rhs(w.block(0), delayed, u, next);
    next = w.block(0) + dt_ * next;
    return;
  }
  model_->Rhs(w.block(0), w.block(num_delays_), u, next);
  next = w.block(0) + dt_ * next;
}

void EulerDiscretization::Jacobian(const WindowView& w, ConstVectorRef u, MatrixRef jacobian,
                                   ModelScratch* scratch) const {
  if (fractional()) return FractionalJacobian(w, u, jacobian, scratch);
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
  if (fractional()) return FractionalHessianContraction(w, u, lambda, hessian, scratch);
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

// f = x^0 + dt F(x^0, d, u) with d = sum_a c_a x^{a}: f_{x^a} = [a = 0] (I + dt F_x) + dt c_a F_d.
void EulerDiscretization::FractionalJacobian(const WindowView& w, ConstVectorRef u,
                                             MatrixRef jacobian, ModelScratch* scratch) const {
  const int n = state_dim(), m = control_dim(), A = num_active();
  std::unique_ptr<ModelScratch> fallback;
  EulerScratch& s = ScratchOf(scratch, fallback, *this);
  Vector& delayed = s.delayed;
  Interpolate(stencil_, w, delayed);
  model_->RhsJacobian(w.block(0), delayed, u, s.jacobian);
  const Matrix& F = s.jacobian;
  for (int a = 0; a < A; ++a)
    jacobian.middleCols(a * n, n) = (dt_ * delayed_weights_[a]) * F.middleCols(n, n);
  jacobian.leftCols(n) += dt_ * F.leftCols(n);
  jacobian.leftCols(n).diagonal().array() += 1.0;
  jacobian.rightCols(m) = dt_ * F.rightCols(m);
}

// z = (x^{a_0}, ..., u) -> y = (x^0, d, u) is linear, y = P z, so lambda . f_zz = dt P^T H P with
// H = lambda . F_yy: block (a, b) = [a = 0][b = 0] H_xx + [a = 0] c_b H_xd + c_a [b = 0] H_dx
// + c_a c_b H_dd, block (a, u) = [a = 0] H_xu + c_a H_du.
void EulerDiscretization::FractionalHessianContraction(const WindowView& w, ConstVectorRef u,
                                                       ConstVectorRef lambda, MatrixRef hessian,
                                                       ModelScratch* scratch) const {
  const int n = state_dim(), m = control_dim(), A = num_active(), size = A * n + m;
  std::unique_ptr<ModelScratch> fallback;
  EulerScratch& s = ScratchOf(scratch, fallback, *this);
  Vector& delayed = s.delayed;
  Interpolate(stencil_, w, delayed);
  model_->RhsHessianContraction(w.block(0), delayed, u, lambda, s.hessian);
  const Matrix& H = s.hessian;
  const auto dd = H.block(n, n, n, n);
  const auto du = H.block(n, 2 * n, n, m);
  // The upper triangle (b >= a), then mirrored: the sums below are not symmetric term by term
  // in floating point, the mirror makes the result exactly symmetric.
  for (int a = 0; a < A; ++a) {
    const double ca = delayed_weights_[a];
    for (int b = a; b < A; ++b)
      hessian.block(a * n, b * n, n, n) = (dt_ * ca * delayed_weights_[b]) * dd;
    hessian.block(a * n, A * n, n, m) = (dt_ * ca) * du;
  }
  // Block 0 is the current state: its own terms (a = 0 row of blocks; a_0 = 0 always).
  for (int b = 0; b < A; ++b)
    hessian.block(0, b * n, n, n) += (dt_ * delayed_weights_[b]) * H.block(0, n, n, n);
  hessian.block(0, 0, n, n) += (dt_ * delayed_weights_[0]) * H.block(n, 0, n, n);
  hessian.block(0, 0, n, n) += dt_ * H.topLeftCorner(n, n);
  hessian.block(0, A * n, n, m) += dt_ * H.block(0, 2 * n, n, m);
  hessian.bottomRightCorner(m, m) = dt_ * H.bottomRightCorner(m, m);
  for (int c = 0; c < size; ++c)
    for (int r = c + 1; r < size; ++r) hessian(r, c) = hessian(c, r);
}

}  // namespace ddpd
