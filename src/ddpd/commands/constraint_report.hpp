// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The lines solve and sweep print about a constrained solve: why it is infeasible (the worst
// hard constraint, its step and violation) and what it ended with.

#include <string>

#include "ddpd/solver/solver.hpp"

namespace ddpd::commands {

// "constraint 'NAME' is violated by V at step I (tolerance T) after O outer iterations".
std::string InfeasibleMessage(const Problem& problem, const SolveSummary& summary,
                              const ConstraintOptions& options);

// "constraints: violation V (tolerance T), O outer iterations, A active"; table may be null
// (then no active count).
std::string ConstraintInfoLine(const Problem& problem, const SolveSummary& summary,
                               const ConstraintTable* table, const ConstraintOptions& options);

}  // namespace ddpd::commands
