// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/commands/constraint_report.hpp"

#include <fmt/format.h>

#include "ddpd/output/result_writer.hpp"

namespace ddpd::commands {

std::string InfeasibleMessage(const Problem& problem, const SolveSummary& summary,
                              const ConstraintOptions& options) {
  const int c = summary.worst_constraint;
  const std::string name = c >= 0 && c < static_cast<int>(problem.constraints.size())
                               ? "'" + problem.constraints[c].name + "'"
                               : "(unknown)";
  return fmt::format(
      "infeasible: constraint {} is violated by {:.6g} at step {} (tolerance {:g}) after {} outer "
      "iteration{}",
      name, summary.constraint_violation, summary.worst_constraint_step, options.tolerance,
      summary.outer_iterations, summary.outer_iterations == 1 ? "" : "s");
}

std::string ConstraintInfoLine(const Problem& problem, const SolveSummary& summary,
                               const ConstraintTable* table, const ConstraintOptions& options) {
  std::string line =
      fmt::format("constraints: violation {:.3g} (tolerance {:g}), {} outer iteration{}",
                  summary.constraint_violation, options.tolerance, summary.outer_iterations,
                  summary.outer_iterations == 1 ? "" : "s");
  if (table)
    line +=
        fmt::format(", {} active", io::CountActiveConstraints(problem, *table, options.tolerance));
  return line;
}

}  // namespace ddpd::commands
