// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Loading a ddpd YAML problem (the file `ddpd solve` reads) into a solvable Problem, for programs
// that embed the library (target ddpd::config). The YAML and JSON libraries stay behind this
// header: what comes out is the core's types only.

#include <string>
#include <vector>

#include "ddpd/config/config_error.hpp"
#include "ddpd/model/problem.hpp"
#include "ddpd/solver/options.hpp"

namespace ddpd {

using ConfigError = io::ConfigError;
using ConfigIssue = io::ConfigIssue;

struct LoadedProblem {
  Problem problem;
  SolverOptions solver_options;  // the config's solver section, defaults filled in
  Matrix initial_controls;       // m x N, from initial_controls (zeros, a constant or a CSV file)
  std::string resolved_config;   // the resolved config as JSON text, as result.json records it
};

// overrides: "key.path=value" texts with the meaning of `ddpd solve --set`. Throws ConfigError
// with every issue found (each with file, line, column, key and message) for a config ddpd
// would refuse.
LoadedProblem LoadProblem(const std::string& path, const std::vector<std::string>& overrides = {});

}  // namespace ddpd
