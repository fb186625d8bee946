// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// A derivative checker for any problem: the analytic Jacobian f_z, the contraction lambda . f_zz
// the stage and terminal cost derivatives and those of every constraint function (blocks g1_x,
// g1_xx, g1_u, ..., g1_N,x for Problem::constraints[0], at the steps where it is imposed)
// against central finite differences, at the
// rollout of the initial controls and at random perturbations of it. Used by `ddpd check` and
// the tests; the models' own unit tests do the same per model.
//
// Differences: for a function g of z, d g / d z_c ~ (g(z + h e_c) - g(z - h e_c)) / (2 h) with
// h = step (1 + |z_c|). Values are differenced for first derivatives (f, L), analytic first
// derivatives for second ones (lambda^T f_z, dL/dz). The error of a block is
//   max over entries |analytic - numeric| / (1 + |numeric|)
// worst over the checked steps and points. With step = 1e-6 the truncation error is about
// step^2 |g'''| and the rounding error about 1e-16 |g| / step, both far below the default
// tolerance 1e-6 for smooth models of moderate scale; a wrong term is off by O(1).

#include <cstdint>
#include <string>
#include <vector>

#include "ddpd/model/problem.hpp"

namespace ddpd {

struct DerivativeCheckOptions {
  int points = 3;              // random perturbations besides the rollout itself (>= 0)
  uint64_t seed = 0;           // of the perturbations and of lambda
  int max_steps = 25;          // steps checked per point, evenly spaced over 0..N-1
  double perturbation = 0.05;  // x -> x + perturbation (|x| + 0.1) U(-1, 1), u likewise
  double step = 1e-6;          // h relative to 1 + |z_c|
  double tolerance = 1e-6;     // a block passes when its error is at most this
};

struct DerivativeBlockCheck {
  std::string block;  // "f_x[j=0]", "f_u", "lambda.f_zz", "L_x", "L_u", "L_xx", "L_ux", "L_uu",
                      // "L_N,x", "L_N,xx"
  double error = 0;   // worst relative error
  int point = 0;      // where it was worst: 0 = the rollout, p = perturbation p
  int step = 0;       // time step i (N for the terminal cost)
  int checked = 0;    // evaluations that entered
};

struct DerivativeCheckReport {
  std::vector<DerivativeBlockCheck> blocks;
  double tolerance = 0;
  bool passed() const;
};

// The bytes CheckDerivatives allocates at once for problem (its largest evaluation: the
// dynamics' dense s x s Hessians, s = stacked_dim(), and the cost's dense n(k+1) x n(k+1) state
// Hessians, analytic and differenced), without the states and controls it is given. For
// `ddpd check`'s memory estimate (config/memory_estimate.hpp), so that a model of 20,000 lags is
// refused before its 3 GB Hessians are allocated.
double DerivativeCheckBytes(const Problem& problem);

// states: n x (N + 1 + k), the rollout of controls (m x N) from the problem's history, stored
// as in Trajectory (column c is the state at time c - k). Throws std::invalid_argument on
// wrong sizes or options.
DerivativeCheckReport CheckDerivatives(const Problem& problem, const Matrix& states,
                                       const Matrix& controls,
                                       const DerivativeCheckOptions& options = {});

}  // namespace ddpd
