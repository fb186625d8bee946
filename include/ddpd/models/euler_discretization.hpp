// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Explicit Euler discretisation of a ContinuousDelayedModel (as in the paper's CSTR):
//   x_{i+1} = x_i + dt * F(x_i, x_{i-k}, u_i),   k = delay steps = tau / dt.
// Active blocks are {0, k} (just {0} when k = 0, where the current and delayed arguments are
// the same state and their derivatives are summed).

#include <memory>
#include <vector>

#include "ddpd/model/continuous_delayed_model.hpp"
#include "ddpd/model/delayed_dynamics.hpp"

namespace ddpd {

class EulerDiscretization final : public DelayedDynamics {
 public:
  EulerDiscretization(std::shared_ptr<const ContinuousDelayedModel> model, double dt,
                      int num_delays);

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

 private:
  std::shared_ptr<const ContinuousDelayedModel> model_;
  double dt_;
  int num_delays_;
  std::vector<int> active_;
};

}  // namespace ddpd
