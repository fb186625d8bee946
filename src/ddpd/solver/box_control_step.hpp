// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The box-constrained control step (Tassa, Mansard & Todorov 2014, "Control-limited
// differential dynamic programming", Sec. III): at step i, with the nominal control u_i,
//   min_d  1/2 d^T Q~_uu d + Q_u^T d   s.t.  lower - u_i <= d <= upper - u_i,
// by a projected-Newton method warm-started from the step this object computed at the same i
// in the previous pass (clipped into the new box). The gain rows of the clamped controls are
// zero; the free rows solve Q~_ff K_f = -Q~_fw with the Cholesky factor of the free block, so the
// result is gain_rows_exact (control_step.hpp).
//
// When the unconstrained step of `inner` already lies in the box, it is the QP's solution (Q~_uu
// positive definite: the QP is strictly convex) and is returned as is, so a solve whose bounds
// never bind has the bits of the unconstrained solve.

#include <memory>

#include "ddpd/model/control_bounds.hpp"
#include "ddpd/solver/control_step.hpp"

namespace ddpd {

// inner: the backend's unconstrained step; horizon: N (one warm start per step).
std::unique_ptr<ControlStep> MakeBoxControlStep(std::unique_ptr<ControlStep> inner,
                                                const ControlBounds& bounds, int horizon);

// Workspace of the box QP, sized m once.
struct BoxQpWorkspace {
  explicit BoxQpWorkspace(int m);
  Vector gradient, trial, target, rhs;
  Eigen::Array<bool, Eigen::Dynamic, 1> free, previous_free;
  Eigen::VectorXi free_index;  // the first num_free entries: the free controls, in order
  Matrix factor;               // Cholesky factor L of the free block, top-left num_free square
  int num_free = 0;
  int iterations = 0;  // projected-Newton iterations of the last solve
};

// The box QP alone (for the step and for tests): minimises 1/2 x^T h x + q^T x over
// lo <= x <= hi from x (clipped first) by projected Newton; h symmetric positive definite (lower
// triangle read). On return x is the solution; ws.free says which controls are free (not
// clamped: not at a bound whose gradient points out of the box) and ws.factor holds the Cholesky
// factor of that free block. Converged when a full, unclipped Newton step on the free face
// leaves the free set unchanged (then the free entries solve the face's system exactly), when
// every control is clamped, or when no descent is left. Returns false if a free block is not
// positive definite. Allocates nothing.
bool SolveBoxQp(const Matrix& h, const Vector& q, const Vector& lo, const Vector& hi, Vector& x,
                BoxQpWorkspace& ws, int max_iterations = 100);

// Solves L L^T z = ws.rhs (the first ws.num_free entries) in place, with the free factor.
void SolveFreeBlock(BoxQpWorkspace& ws);

}  // namespace ddpd
