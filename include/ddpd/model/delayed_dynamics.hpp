// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Delayed discrete dynamics x_{i+1} = f(x_i, ..., x_{i-k}, u_i)   (paper, eq:fdelay).
//
// A model declares which window blocks f depends on ("active blocks", ascending). The solver
// skips every other block: for the CSTR only j = 0 and j = k are active. Derivatives are
// written over the stacked variable z = (x^{a_0}, ..., x^{a_{A-1}}, u), of size A*n + m:
//   jacobian  n x (A n + m)          = [f_{x^{a_0}} ... f_{x^{a_{A-1}}}  f_u]
//   hessian   (A n + m) x (A n + m)  = sum_p lambda[p] * d^2 f[p] / dz dz   (the contraction
//             V'_0 . f_zz of eq:coeffdelay; the rank-3 tensor is never formed).

#include <memory>
#include <vector>

#include "ddpd/core/window.hpp"

namespace ddpd {

// Per-caller scratch a model may need to evaluate without allocating (one per thread).
class ModelScratch {
 public:
  virtual ~ModelScratch() = default;
};

class DelayedDynamics {
 public:
  virtual ~DelayedDynamics() = default;

  virtual int state_dim() const = 0;
  virtual int control_dim() const = 0;
  virtual int num_delays() const = 0;  // k
  // Blocks j in 0..k that f depends on, strictly ascending.
  virtual const std::vector<int>& active_blocks() const = 0;

  virtual std::unique_ptr<ModelScratch> CreateScratch() const { return nullptr; }

  // scratch: null, or what this model's CreateScratch() returned (not another model's). Every
  // model accepts null: one that needs scratch then makes a temporary one, which allocates, so
  // the solver's and the simulator's loops always pass their own.

  // next = f(w, u).
  virtual void Next(const WindowView& w, ConstVectorRef u, VectorRef next,
                    ModelScratch* scratch) const = 0;
  // jacobian (n x (A n + m)), see the header comment for the column order.
  virtual void Jacobian(const WindowView& w, ConstVectorRef u, MatrixRef jacobian,
                        ModelScratch* scratch) const = 0;
  // hessian = lambda . f_zz ((A n + m) square, symmetric).
  virtual void HessianContraction(const WindowView& w, ConstVectorRef u, ConstVectorRef lambda,
                                  MatrixRef hessian, ModelScratch* scratch) const = 0;

  // dt when f is an explicit Euler step x_i + dt F(...) of an ode (then f_0 - I = dt F_x, whose
  // eigenvalues the solver checks against Euler's stability region), 0 for any other model.
  virtual double explicit_euler_step() const { return 0.0; }

  int num_active() const { return static_cast<int>(active_blocks().size()); }
  int stacked_dim() const { return num_active() * state_dim() + control_dim(); }
};

}  // namespace ddpd
