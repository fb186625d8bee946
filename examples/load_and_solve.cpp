// SPDX-License-Identifier: BSD-3-Clause
// A ddpd YAML problem (the file `ddpd solve` reads) loaded and solved inside a program, with
// --set-style overrides: usage `load_and_solve CONFIG [KEY=VALUE ...]`. A config ddpd would
// refuse is reported issue by issue (file:line:column, key, message), exit 2.

#include <cstdio>
#include <string>
#include <vector>

#include "ddpd/config/load_problem.hpp"
#include "ddpd/ddpd.hpp"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s CONFIG [KEY=VALUE ...]\n", argv[0]);
    return 2;
  }
  const std::vector<std::string> overrides(argv + 2, argv + argc);
  ddpd::LoadedProblem loaded;
  try {
    loaded = ddpd::LoadProblem(argv[1], overrides);
  } catch (const ddpd::ConfigError& error) {
    for (const ddpd::ConfigIssue& issue : error.issues())
      std::fprintf(stderr, "%s\n", issue.ToString().c_str());
    return 2;
  }
  ddpd::Solver solver(loaded.problem, loaded.solver_options);
  const ddpd::SolveSummary summary = solver.Solve(loaded.initial_controls);
  std::printf("%s: n = %d, m = %d, k = %d, N = %d\n", argv[1], loaded.problem.state_dim(),
              loaded.problem.control_dim(), loaded.problem.num_delays(), loaded.problem.horizon);
  std::printf("%s; J = %.15g\n", summary.Message().c_str(), summary.final_cost);
  return summary.status == ddpd::SolverStatus::kConverged ? 0 : 1;
}
