// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// A solve whose policy or trajectory is not finite (a derivative of the model or of the cost
// is not finite on the way, e.g. pow(x, x) at x = 0, whose derivative x^x (log x + 1) is -inf)
// writes nothing: solve, sweep and mpc exit with kExitNoSolution and name where it happened.

#include <string>

#include "ddpd/config/problem_config.hpp"
#include "ddpd/solver/trajectory.hpp"

namespace ddpd::commands {

// Every state, control, feed-forward and gain entry is finite.
bool SolutionFinite(const Trajectory& trajectory, const Policy& policy);

// Where along trajectory the problem's model or cost first stops being finite, named with the
// config's expressions, e.g. "model equation x: pow(x, x) + u: its derivative with respect to x
// is -inf at step 0 (t = 0; x = 0, u = 0)"; "" when every value and derivative there is finite
// (then the backward pass itself overflowed). problem: the config's problem (horizon that of
// trajectory, times as trajectory's windows carry them).
std::string DescribeNonFinite(const io::ProblemConfig& config, const Problem& problem,
                              const Trajectory& trajectory);

// The whole message: DescribeNonFinite, or the overflow, prefixed by what (e.g. "solve").
std::string NonFiniteMessage(const std::string& what, const io::ProblemConfig& config,
                             const Problem& problem, const Trajectory& trajectory);

}  // namespace ddpd::commands
