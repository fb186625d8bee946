// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The constraints of a problem along a trajectory: per step and constraint, the value g, the
// multiplier and whether it is imposed there. The solver fills one at its returned trajectory
// (Solver::constraints()); EvaluateConstraints fills the values for any trajectory (a simulated
// closed loop, say).

#include <memory>
#include <vector>

#include "ddpd/solver/trajectory.hpp"

namespace ddpd {

struct ConstraintTable {
  // (N + 1) x C: row i is step i, column c is Problem::constraints[c].
  Matrix value;       // g (satisfied: <= 0 for an inequality, == 0 for an equality); 0 where
                      // not imposed
  Matrix multiplier;  // the Lagrange multiplier (>= 0 for an inequality; a soft l2
                      // constraint's is its penalty's slope 2 w max(0, g)); 0 where not imposed
  Eigen::Matrix<bool, Eigen::Dynamic, Eigen::Dynamic> imposed;

  int num_constraints() const { return static_cast<int>(value.cols()); }
  // max(g, 0) of an inequality, |g| of an equality, 0 where not imposed.
  double Violation(const Problem& problem, int i, int c) const;
  // The largest violation over hard constraints (soft ones too when include_soft), and where
  // (constraint index and step, -1 when nothing is violated).
  struct Worst {
    double violation = 0;
    int constraint = -1, step = -1;
  };
  Worst WorstViolation(const Problem& problem, bool include_soft = false) const;
};

// Sizes table for problem (values and multipliers zero).
void ResizeConstraintTable(const Problem& problem, ConstraintTable& table);

// The per-caller scratch of the constraints' functions, made once (one per thread).
struct ConstraintScratches {
  explicit ConstraintScratches(const Problem& problem);
  std::vector<std::unique_ptr<CostScratch>> stage, terminal;
};

// Writes g of every constraint at every step where it is imposed into table.value (sized by
// ResizeConstraintTable for the same problem); multipliers are left as they are. Allocates
// nothing.
void EvaluateConstraints(const Problem& problem, const Trajectory& trajectory,
                         ConstraintScratches& scratches, ConstraintTable& table);

}  // namespace ddpd
