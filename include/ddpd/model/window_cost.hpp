// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Stage and terminal costs over the delay window: L(w_i, u_i) and L_N(w_N).
//
// Most costs are block-separable: L = l_0(x^0, u) + sum_{j>=1} l_j(x^j). So the state Hessian
// is block diagonal (L_{x^j x^l} = 0 for j != l) and only block 0 couples with u (L_{x^0 u}).
// That covers every cost in the paper (window sums, current-state costs, the pendulum angle)
// and lets the backward pass add cost curvature block by block.
//
// A cost that reads several lags in one term (a rate penalty (u - lag(u, 1))^2 on a carried
// past control, a velocity proxy (x - lag(x, 1)) / dt) declares the other blocks it couples in
// coupling(): pairs (j, l) with a cross Hessian L_{x^j x^l}, and blocks j >= 1 coupled with u.
// The solver adds those as a separate step, only for a cost that declares any, so that a
// separable cost takes the block-diagonal path alone.

#include <memory>
#include <utility>
#include <vector>

#include "ddpd/core/window.hpp"

namespace ddpd {

// The blocks beyond the separable form a cost's second derivatives may have.
struct CostCoupling {
  std::vector<std::pair<int, int>> state_pairs;  // (j, l), 0 <= j < l <= k: L_{x^j x^l}
  std::vector<int> control_blocks;               // j >= 1: L_{x^j u} (block 0 is cross_hessian)

  bool empty() const { return state_pairs.empty() && control_blocks.empty(); }
};

struct CostDerivatives {
  Matrix state_gradient;    // n x (k+1): column j = dL/dx^j
  Vector control_gradient;  // m
  Matrix state_hessian;     // n x n(k+1): block j = d2L/dx^j dx^j
  Matrix cross_hessian;     // n x m: d2L/dx^0 du
  Matrix control_hessian;   // m x m
  // For the cost's coupling(): block p of pair_hessian (n x n) is L_{x^j x^l} for its
  // state_pairs[p] = (j, l) (rows x^j); block q of block_cross_hessian (n x m) is L_{x^j u} for
  // its control_blocks[q]. Empty for a separable cost.
  Matrix pair_hessian;         // n x n P
  Matrix block_cross_hessian;  // n x m Q

  // Sizes everything for a separable cost (no coupling blocks).
  void Resize(int n, int m, int num_blocks);
  // Grows the coupling blocks to hold coupling's (never shrinks: one CostDerivatives serves a
  // stage and a terminal cost). A cost that couples blocks sizes them itself when they are too
  // small, which allocates: the solver's loops call this once up front.
  void FitCoupling(int n, int m, const CostCoupling& coupling);
};

// Per-caller scratch a cost may need to evaluate without allocating (one per thread), as
// ModelScratch is for the dynamics.
class CostScratch {
 public:
  virtual ~CostScratch() = default;
};

class WindowCost {
 public:
  virtual ~WindowCost() = default;

  virtual std::unique_ptr<CostScratch> CreateScratch() const { return nullptr; }

  // scratch: null, or what this cost's CreateScratch() returned (not another cost's). Every cost
  // accepts null: one that needs scratch then makes a temporary one, which allocates, so the
  // solver's and the simulator's loops always pass their own.

  // A terminal cost is evaluated with an empty u (m = 0 in its derivatives).
  virtual double Value(const WindowView& w, ConstVectorRef u, CostScratch* scratch) const = 0;
  virtual void Derivatives(const WindowView& w, ConstVectorRef u, CostDerivatives& out,
                           CostScratch* scratch) const = 0;
  // Whether d2L/dx^j dx^j can be nonzero; lets the solver skip empty blocks.
  virtual bool HasStateHessianBlock(int j) const = 0;
  // The cross-block terms Derivatives writes (see the header comment); none by default.
  virtual const CostCoupling& coupling() const;
};

}  // namespace ddpd
