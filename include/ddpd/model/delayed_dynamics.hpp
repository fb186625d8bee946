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

// Input delays (dead time). A model whose f reads past controls u_{i-l}, l >= 1, carries them in
// its window: its state is (x, p), x the model's own model_states states and, appended after
// them, p_h = u_{i-1}[controls[h]] for h = 0..H-1, so that u_{i-l}[controls[h]] is p_h at lag
// l - 1 (window block l - 1). f's rows for p copy the control: p_{i+1} = u_i. The solver needs
// nothing else (the shift of the window relabels past controls as it does past states); outputs
// show x alone and report the gains on p as gains on past controls.
struct ControlHistory {
  int model_states = 0;          // n_x; state_dim() = n_x + controls.size()
  std::vector<int> controls;     // the carried controls, ascending
  std::vector<int> longest_lag;  // per carried control: the longest lag read (steps, >= 1)
};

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

  // Past controls carried in the state (see ControlHistory); null when f reads none.
  virtual const ControlHistory* control_history() const { return nullptr; }
  // n_x: the model's own states, without carried past controls.
  int model_state_dim() const {
    const ControlHistory* h = control_history();
    return h ? h->model_states : state_dim();
  }

  int num_active() const { return static_cast<int>(active_blocks().size()); }
  int stacked_dim() const { return num_active() * state_dim() + control_dim(); }
};

}  // namespace ddpd
