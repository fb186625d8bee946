// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The cost the inner (box-)DDP solve minimises in the augmented-Lagrangian outer loop: the
// problem's stage (or terminal) cost plus one term psi per constraint imposed at the step,
//   psi(g) = max over mu in [lo, hi] of  mu g - (mu - lambda)^2 / (2 rho),
// the proximal (Moreau) form of the constraint's indicator or soft penalty, with the step's
// multiplier lambda and the constraint's penalty rho from the outer loop. Its maximiser
//   mu* = clamp(lambda + rho g, lo, hi)
// is the multiplier estimate, psi' = mu* and psi'' = rho where lo < lambda + rho g < hi (else 0):
//   hard inequality g <= 0: [0, inf)   (psi = ((max(0, lambda + rho g))^2 - lambda^2) / (2 rho))
//   hard equality   g == 0: (-inf, inf) (psi = lambda g + rho g^2 / 2)
//   soft l1 (weight w):     [0, w], equality [-w, w]: the exact penalty w max(0, g) (w |g|)
//                           smoothed, so that it stays twice differentiable for DDP;
//   soft l2 (weight w):     w max(0, g)^2 (w g^2) itself, no multiplier to update.
// Derivatives by the chain rule: psi' grad g + psi'' grad g grad g^T + psi' Hess g. The outer
// product couples every pair of blocks g reads: coupling() is the base cost's plus those
// pairs, so a constraint on one block (x4 <= 0.02) keeps a separable cost separable.
// A term with psi' = psi'' = 0 (an inactive inequality) adds nothing, not even zeros, so
// constraints that never bind leave the solve's bits unchanged.

#include <memory>
#include <vector>

#include "ddpd/model/path_constraint.hpp"
#include "ddpd/model/window_cost.hpp"

namespace ddpd {

// What the outer loop sets between inner solves and the augmented cost reads.
struct AugmentedMultipliers {
  Matrix lambda;   // (N + 1) x C: row i, column c the multiplier of constraint c at step i
  Vector penalty;  // C: rho of each constraint
};

struct PenaltyTerm {
  double value = 0, slope = 0, curvature = 0;  // psi, psi', psi''
  double multiplier = 0;                       // mu* (soft l2: psi')
};
// psi of c at g (g = sign * function value), lambda and rho.
PenaltyTerm Penalize(const Constraint& c, double g, double lambda, double rho);

class AugmentedLagrangianCost final : public WindowCost {
 public:
  // terminal: wraps the terminal cost with the constraints imposed at i = N; otherwise the
  // stage cost with those imposed at steps i < N (the step is the window's time / dt).
  AugmentedLagrangianCost(std::shared_ptr<const WindowCost> base,
                          const std::vector<Constraint>& constraints, bool terminal, int state_dim,
                          int control_dim, int num_delays, int horizon, double time_step,
                          std::shared_ptr<const AugmentedMultipliers> multipliers);

  std::unique_ptr<CostScratch> CreateScratch() const override;
  double Value(const WindowView& w, ConstVectorRef u, CostScratch* scratch) const override;
  void Derivatives(const WindowView& w, ConstVectorRef u, CostDerivatives& out,
                   CostScratch* scratch) const override;
  bool HasStateHessianBlock(int j) const override;
  const CostCoupling& coupling() const override { return coupling_; }

 private:
  struct Term {  // one constraint this cost imposes
    int index;   // in Problem::constraints
    const Constraint* constraint;
    const WindowCost* function;
    std::vector<int> function_pairs;   // per pair of the function's coupling: index in coupling_
    std::vector<int> function_blocks;  // per control block of the function's: index in coupling_
    std::vector<int> outer_pairs;      // per (a, b), a < b in blocks: index in coupling_
    std::vector<int> outer_blocks;     // per block j >= 1 in blocks (with u): index in coupling_
  };
  struct Scratch;
  int StepOf(const WindowView& w) const;
  double TermValue(const Term& t, const WindowView& w, ConstVectorRef u, int step,
                   CostScratch* scratch, PenaltyTerm& term) const;

  std::shared_ptr<const WindowCost> base_;
  std::vector<Term> terms_;
  bool terminal_;
  int n_, m_, k_, horizon_;
  double time_step_;
  std::shared_ptr<const AugmentedMultipliers> multipliers_;
  CostCoupling coupling_;
  int base_pairs_ = 0, base_blocks_ = 0;
  std::vector<char> hessian_blocks_;
};

}  // namespace ddpd
