// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The control step of a backward pass (docs/algorithm.md, "Policy"): from the regularised
// Q~_uu, the gradient Q_u and the regularised cross term Q~_wu = Q~_uw^T (one row per window
// state, s = (k+1)n rows, in the caller's row order), the open-loop step d and the gains K,
// written as K^T (s x m, the same rows). Both passes call it at every step; unconstrained it is
//   d = -Q~_uu^{-1} Q_u,   K^T = -Q~_wu Q~_uu^{-1}
// and a box-constrained QP (Tassa, Mansard & Todorov 2014: projected Newton, clamped controls
// get zero gain rows, the gains use the factor of the free subspace) can take its place.
//
// The value update after the step, V_jl = Q_jl + K_j^T M_l + Q_ju K_l with M = Q_uu K + Q_uw,
// may drop K^T M only where it vanishes. It does when every row r of K is either zero or solves
// its row of Q~_uu K = -Q~_uw exactly (K^T M = sum_r K_r^T M_r, and M_r = 0 on the solved rows)
// and Q~_uu = Q_uu, Q~_uw = Q_uw (no regularisation). The first half is the step's to say, per
// step; the second is the caller's (mu = 0). The unconstrained step solves every row; a projected
// Newton step with clamped rows zero and the free rows solved through the free block's exact
// factor also qualifies; damped, clipped or approximately factored gains do not.

#include <memory>

#include "ddpd/core/window.hpp"

namespace ddpd {

struct ControlStepResult {
  bool defined = false;  // false: Q~_uu not positive definite (or not finite); d, K unspecified
  // True when every row of K is zero or solves its row of Q~_uu K = -Q~_uw (exactly, up to
  // rounding), as the unconstrained step's always do: then K^T (Q~_uu K + Q~_uw) = 0.
  bool gain_rows_exact = false;
};

class ControlStep {
 public:
  virtual ~ControlStep() = default;
  // q_uu_reg: m x m, symmetric (only its lower triangle need be read); q_u: m; q_wu_reg: s x m.
  // Writes d (m) and gains_t = K^T (s x m). Allocates nothing (workspaces sized by the maker).
  virtual ControlStepResult Compute(const Matrix& q_uu_reg, const Vector& q_u,
                                    const Matrix& q_wu_reg, Vector& d, MatrixRef gains_t) = 0;
  // Called by both passes just before Compute at step i with the nominal control u_i (a
  // box-constrained step needs u_i for its bounds on d, lower - u_i <= d <= upper - u_i, and i
  // for its warm start); the unconstrained steps ignore it.
  virtual void BeginStep(int /*i*/, ConstVectorRef /*nominal_control*/) {}
  // Called at the start of every solve: forgets whatever an earlier pass left (warm starts), so
  // that a solve depends on its arguments alone.
  virtual void Reset() {}
};

// The unconstrained step through an explicit inverse of Q~_uu (small_cholesky.hpp) and one
// small product K^T = Q~_wu (-Q~_uu^{-1}): the structured pass's (cheapest for m of a few units).
std::unique_ptr<ControlStep> MakeInverseControlStep(int m);

// The unconstrained step through Eigen's LLT and its triangular solves on K = -Q~_uu^{-1} Q~_uw:
// the dense reference's (an independent computation of the same step).
std::unique_ptr<ControlStep> MakeLltControlStep(int m, int s);

}  // namespace ddpd
