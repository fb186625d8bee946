// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Turns a validated ProblemConfig into the solver's Problem and the initial
// control sequence.

#include "ddpd/config/problem_config.hpp"
#include "ddpd/model/problem.hpp"

namespace ddpd::io {

Problem BuildProblem(const ProblemConfig& config);
// The plant of `ddpd simulate`: simulation.plant if given, else the problem's own model and
// history; its cost is the config's cost over the plant's delay window. Throws ConfigError if
// a quadratic cost does not fit the plant's sizes.
Problem BuildPlant(const ProblemConfig& config);
// The plant of `ddpd mpc`: mpc.plant if given, else the problem's own model and history, run for
// mpc.steps steps (its horizon) under the config's cost over the plant's window.
Problem BuildMpcPlant(const ProblemConfig& config);

// m x N from initial_controls (zeros, a constant, or a CSV file). Throws ConfigError for an
// unreadable or inconsistent file.
Matrix BuildInitialControls(const ProblemConfig& config);

}  // namespace ddpd::io
