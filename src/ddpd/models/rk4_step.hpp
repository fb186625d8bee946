// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The classical RK4 step of the models that integrate an ODE (the pendulum, the cart-pole), one
// loop for their values and for their exact derivatives: the state type decides what a stage
// carries (plain doubles, Dual2 numbers of models/second_order_dual.hpp, or the pendulum's
// hand-propagated value with derivatives), the stage structure is the same for all. With
// h = dt / substeps, per substep:
//   k1 = F(x), k2 = F(x + h/2 k1), k3 = F(x + h/2 k2), k4 = F(x + h k3),
//   x <- x + h/6 (k1 + 2 k2 + 2 k3 + k4)
// summed in that order; the control is held constant (F closes over it). The derivatives are
// those of this discrete map, so they are exact for the f the solver rolls out.
//
// The arithmetic is the state type's own, through an `arithmetic` object with
//   State Stage(const State& x, double c, const State& k)   // x + c k
//   void Advance(State& x, double w, k1, k2, k3, k4)        // x <- x + w (k1 + 2 k2 + 2 k3 + k4)
// so that each model keeps the exact floating-point operations, in their order, that it had.

namespace ddpd {

template <class State, class Rhs, class Arithmetic>
State Rk4Step(State x, double dt, int substeps, const Rhs& rhs, const Arithmetic& arithmetic) {
  const double h = dt / substeps;
  for (int s = 0; s < substeps; ++s) {
    const State k1 = rhs(x);
    const State k2 = rhs(arithmetic.Stage(x, 0.5 * h, k1));
    const State k3 = rhs(arithmetic.Stage(x, 0.5 * h, k2));
    const State k4 = rhs(arithmetic.Stage(x, h, k3));
    arithmetic.Advance(x, h / 6.0, k1, k2, k3, k4);
  }
  return x;
}

// For vectors with their own operators (Eigen's fixed-size vectors).
struct VectorRk4Arithmetic {
  template <class V>
  V Stage(const V& x, double c, const V& k) const {
    return x + c * k;
  }
  template <class V>
  void Advance(V& x, double w, const V& k1, const V& k2, const V& k3, const V& k4) const {
    x += w * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
};

// For std::array states, one scalar operation at a time (the scalar may be a Dual2).
struct ElementwiseRk4Arithmetic {
  template <class A>
  A Stage(const A& x, double c, const A& k) const {
    A out;
    for (size_t i = 0; i < x.size(); ++i) out[i] = x[i] + c * k[i];
    return out;
  }
  template <class A>
  void Advance(A& x, double w, const A& k1, const A& k2, const A& k3, const A& k4) const {
    for (size_t i = 0; i < x.size(); ++i)
      x[i] = x[i] + w * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
  }
};

}  // namespace ddpd
