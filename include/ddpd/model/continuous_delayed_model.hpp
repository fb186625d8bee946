// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Continuous-time model with one state delay: dx/dt = F(x(t), x(t - tau), u(t)).
// Derivatives over the stacked variable y = (x, x_delayed, u), of size 2n + m:
//   jacobian  n x (2n + m) = [F_x  F_xd  F_u]
//   hessian   (2n + m)^2   = sum_p lambda[p] d2F[p]/dy dy

#include "ddpd/core/window.hpp"

namespace ddpd {

class ContinuousDelayedModel {
 public:
  virtual ~ContinuousDelayedModel() = default;
  virtual int state_dim() const = 0;
  virtual int control_dim() const = 0;
  // Whether F depends on x(t - tau) at all (else the delayed Jacobian block is zero).
  virtual bool uses_delayed_state() const = 0;

  virtual void Rhs(ConstVectorRef x, ConstVectorRef x_delayed, ConstVectorRef u,
                   VectorRef xdot) const = 0;
  virtual void RhsJacobian(ConstVectorRef x, ConstVectorRef x_delayed, ConstVectorRef u,
                           MatrixRef jacobian) const = 0;
  virtual void RhsHessianContraction(ConstVectorRef x, ConstVectorRef x_delayed, ConstVectorRef u,
                                     ConstVectorRef lambda, MatrixRef hessian) const = 0;
};

}  // namespace ddpd
