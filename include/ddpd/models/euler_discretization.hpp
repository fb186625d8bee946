// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Explicit Euler discretisation of a ContinuousDelayedModel (as in the paper's CSTR):
//   x_{i+1} = x_i + dt * F(x_i, x(t_i - tau), u_i).
// A whole delay tau = k dt reads x(t_i - tau) = x_{i-k}: active blocks {0, k} (just {0} when
// k = 0, where the current and delayed arguments are the same state and their derivatives are
// summed). A delay between slots reads the interpolation sum_j c_j x_{i-j} of
// models/delay_interpolation.hpp: the window is the oldest lag read and the active blocks are 0
// and the lags read; since the c_j are constants, the derivatives of the step are F's spread
// over those blocks with the weights (f_z: c_j F_d; lambda . f_zz: c_a c_b on the delayed-delayed
// block, c_a on the cross blocks), exact.

#include <memory>
#include <vector>

#include "ddpd/model/continuous_delayed_model.hpp"
#include "ddpd/model/delayed_dynamics.hpp"
#include "ddpd/models/delay_interpolation.hpp"

namespace ddpd {

class EulerDiscretization final : public DelayedDynamics {
 public:
  EulerDiscretization(std::shared_ptr<const ContinuousDelayedModel> model, double dt,
                      int num_delays);
  // A delay of delay_steps = tau / dt steps (>= 0, finite). Within core/delay_steps.hpp's
  // tolerance of a whole number k it is exactly EulerDiscretization(model, dt, k); otherwise
  // x(t_i - tau) is `interpolation` of the slots around it and k is
  // FractionalDelayWindow(delay_steps, interpolation).
  EulerDiscretization(std::shared_ptr<const ContinuousDelayedModel> model, double dt,
                      double delay_steps, DelayInterpolation interpolation);

  int state_dim() const override { return model_->state_dim(); }
  int control_dim() const override { return model_->control_dim(); }
  int num_delays() const override { return num_delays_; }
  const std::vector<int>& active_blocks() const override { return active_; }
  std::unique_ptr<ModelScratch> CreateScratch() const override;

  void Next(const WindowView& w, ConstVectorRef u, VectorRef next,
            ModelScratch* scratch) const override;
  void Jacobian(const WindowView& w, ConstVectorRef u, MatrixRef jacobian,
                ModelScratch* scratch) const override;
  void HessianContraction(const WindowView& w, ConstVectorRef u, ConstVectorRef lambda,
                          MatrixRef hessian, ModelScratch* scratch) const override;

  double dt() const { return dt_; }
  double explicit_euler_step() const override { return dt_; }
  // Whether x(t_i - tau) is interpolated (the delay is not a whole number of steps).
  bool fractional() const { return !delayed_weights_.empty(); }

 private:
  void FractionalJacobian(const WindowView& w, ConstVectorRef u, MatrixRef jacobian,
                          ModelScratch* scratch) const;
  void FractionalHessianContraction(const WindowView& w, ConstVectorRef u, ConstVectorRef lambda,
                                    MatrixRef hessian, ModelScratch* scratch) const;

  std::shared_ptr<const ContinuousDelayedModel> model_;
  double dt_;
  int num_delays_;
  std::vector<int> active_;
  // Fractional delays only (else empty): the interpolation stencil, and per active block a the
  // weight c_{active_[a]} of that block in x(t_i - tau) (0 where it is only the current state).
  DelayStencil stencil_;
  std::vector<double> delayed_weights_;
};

}  // namespace ddpd
