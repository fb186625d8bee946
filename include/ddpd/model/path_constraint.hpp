// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Constraints beyond the control box: g(w_i, u_i) <= 0 or g(w_i, u_i) == 0 at a range of steps,
// on current and delayed states (any block of the window) and on the control. Each is a scalar
// function with exact first and second derivatives, held as a WindowCost whose value is the
// function (so one derivative machinery, and the expression compiler, serve costs and
// constraints alike). The solver enforces them by an augmented-Lagrangian outer loop around
// Delayed DDP (docs/algorithm.md, "Constraints"); the control box stays in the inner QP.

#include <memory>
#include <string>
#include <vector>

#include "ddpd/model/window_cost.hpp"

namespace ddpd {

enum class ConstraintType { kInequality, kEquality };  // g <= 0; g == 0

// Where a constraint is imposed:
//   kStates:   i = 1..N, a function of the window alone (x_0 and the history are given);
//   kControls: i = 0..N-1, reads u_i (and any states of window i);
//   kTerminal: i = N, on the terminal window.
enum class ConstraintSteps { kStates, kControls, kTerminal };

// A soft constraint is a penalty, never a reason to call a problem infeasible:
//   l1: weight * max(0, g) (exact: it holds whenever some multiplier <= weight would do);
//   l2: weight * max(0, g)^2.
// Equalities are penalised on |g| (l1) or g^2 (l2).
enum class SoftPenalty { kNone, kL1, kL2 };

struct Constraint {
  std::string name;  // as written in the config, for outputs and messages
  ConstraintType type = ConstraintType::kInequality;
  ConstraintSteps steps = ConstraintSteps::kStates;
  // g = sign * (value of the function). stage: on (w_i, u_i) at the stage steps (i < N);
  // terminal: a terminal WindowCost (empty u) on w_N. kStates needs both, kControls the stage
  // one, kTerminal the terminal one; the other may be null.
  std::shared_ptr<const WindowCost> stage, terminal;
  double sign = 1.0;  // +1 or -1 (so "a >= b" compiles as a - b with sign -1)
  // The window blocks j (0 = current state) whose states g reads, sorted and unique, and whether
  // it reads u: the outer product of its gradient couples exactly these (CostCoupling).
  std::vector<int> blocks;
  bool reads_controls = false;
  SoftPenalty soft = SoftPenalty::kNone;
  double soft_weight = 0;  // > 0 when soft

  bool hard() const { return soft == SoftPenalty::kNone; }
  // Whether the constraint is imposed at step i of a horizon N.
  bool ImposedAt(int i, int horizon) const {
    switch (steps) {
      case ConstraintSteps::kStates:
        return i >= 1 && i <= horizon;
      case ConstraintSteps::kControls:
        return i >= 0 && i < horizon;
      case ConstraintSteps::kTerminal:
        return i == horizon;
    }
    return false;
  }
};

}  // namespace ddpd
