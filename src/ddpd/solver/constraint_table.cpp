// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/solver/constraint_table.hpp"

#include <cmath>

namespace ddpd {

double ConstraintTable::Violation(const Problem& problem, int i, int c) const {
  if (!imposed(i, c)) return 0.0;
  const double g = value(i, c);
  return problem.constraints[c].type == ConstraintType::kEquality ? std::abs(g) : std::max(g, 0.0);
}

ConstraintTable::Worst ConstraintTable::WorstViolation(const Problem& problem,
                                                       bool include_soft) const {
  Worst worst;
  for (int c = 0; c < num_constraints(); ++c) {
    if (!include_soft && !problem.constraints[c].hard()) continue;
    for (int i = 0; i < value.rows(); ++i) {
      const double v = Violation(problem, i, c);
      if (v > worst.violation) worst = {v, c, i};
    }
  }
  return worst;
}

void ResizeConstraintTable(const Problem& problem, ConstraintTable& table) {
  const int rows = problem.horizon + 1;
  const int cols = static_cast<int>(problem.constraints.size());
  table.value.setZero(rows, cols);
  table.multiplier.setZero(rows, cols);
  table.imposed.resize(rows, cols);
  for (int c = 0; c < cols; ++c)
    for (int i = 0; i < rows; ++i)
      table.imposed(i, c) = problem.constraints[c].ImposedAt(i, problem.horizon);
}

ConstraintScratches::ConstraintScratches(const Problem& problem) {
  for (const Constraint& c : problem.constraints) {
    stage.push_back(c.stage ? c.stage->CreateScratch() : nullptr);
    terminal.push_back(c.terminal ? c.terminal->CreateScratch() : nullptr);
  }
}

void EvaluateConstraints(const Problem& problem, const Trajectory& trajectory,
                         ConstraintScratches& scratches, ConstraintTable& table) {
  const int N = problem.horizon;
  for (int c = 0; c < table.num_constraints(); ++c) {
    const Constraint& con = problem.constraints[c];
    for (int i = 0; i <= N; ++i) {
      if (!table.imposed(i, c)) continue;
      const double f =
          i < N ? con.stage->Value(trajectory.window(i), trajectory.controls.col(i),
                                   scratches.stage[c].get())
                : con.terminal->Value(trajectory.window(N), Vector(), scratches.terminal[c].get());
      table.value(i, c) = con.sign * f;
    }
  }
}

}  // namespace ddpd
