// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Stage and terminal costs over the delay window: L(w_i, u_i) and L_N(w_N).
//
// Costs are block-separable: L = l_0(x^0, u) + sum_{j>=1} l_j(x^j). So the state Hessian is
// block diagonal (L_{x^j x^l} = 0 for j != l) and only block 0 couples with u (L_{x^0 u}).
// That covers every cost in the paper (window sums, current-state costs, the pendulum angle)
// and lets the backward pass add cost curvature block by block.

#include <memory>

#include "ddpd/core/window.hpp"

namespace ddpd {

struct CostDerivatives {
  Matrix state_gradient;    // n x (k+1): column j = dL/dx^j
  Vector control_gradient;  // m
  Matrix state_hessian;     // n x n(k+1): block j = d2L/dx^j dx^j
  Matrix cross_hessian;     // n x m: d2L/dx^0 du
  Matrix control_hessian;   // m x m

  void Resize(int n, int m, int num_blocks);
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
};

}  // namespace ddpd
