// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/commands/check_command.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstdio>

#include "ddpd/commands/config_loading.hpp"
#include "ddpd/commands/exit_codes.hpp"
#include "ddpd/config/memory_estimate.hpp"
#include "ddpd/config/registry/problem_builder.hpp"
#include "ddpd/model/derivative_check.hpp"
#include "ddpd/solver/rollout.hpp"

namespace ddpd::commands {

int RunCheck(const CheckCommandOptions& o) {
  const LoadedProblemConfig loaded = LoadConfigAndControls(o.config_path, o.overrides);
  if (loaded.exit_code != kExitSuccess) return loaded.exit_code;
  const io::ProblemConfig& config = loaded.config;
  const Matrix& initial_controls = loaded.initial_controls;
  const Problem problem = io::BuildProblem(config);
  if (const int code = CheckMemoryOrReport([&] { return io::EstimateCheckMemory(config, problem); },
                                           o.max_memory, config.memory_limit, o.config_path);
      code != kExitSuccess)
    return code;
  Trajectory rollout(problem);
  rollout.controls = initial_controls;
  RolloutWorkspace workspace(problem);
  if (!RolloutOpenLoop(problem, rollout, workspace)) {
    spdlog::error("{}: the rollout of the initial controls is not finite; nothing to check at",
                  o.config_path);
    return kExitNoSolution;
  }
  DerivativeCheckOptions options;
  options.points = o.points;
  options.seed = o.seed;
  options.tolerance = o.tolerance;
  const DerivativeCheckReport report =
      CheckDerivatives(problem, rollout.states, rollout.controls, options);
  if (!o.quiet) {
    std::printf("%-14s %12s  %-8s %6s  %s\n", "block", "worst error", "at point", "step", "checks");
    for (const auto& b : report.blocks)
      std::printf("%-14s %12.3e  %-8d %6d  %d%s\n", b.block.c_str(), b.error, b.point, b.step,
                  b.checked, b.error <= report.tolerance ? "" : "  FAILS");
  }
  const int failing = static_cast<int>(
      std::count_if(report.blocks.begin(), report.blocks.end(),
                    [&](const auto& b) { return !(b.error <= report.tolerance); }));
  std::printf(
      "ddpd check: %s: %s (%s model, n = %d, m = %d, k = %d; the rollout and %d perturbations, "
      "seed %llu; "
      "error = |analytic - central difference| / (1 + |central difference|), tolerance %.0e)\n",
      o.config_path.c_str(),
      report.passed() ? ("all " + std::to_string(report.blocks.size()) + " blocks agree").c_str()
                      : (std::to_string(failing) + " of " + std::to_string(report.blocks.size()) +
                         " blocks disagree")
                            .c_str(),
      config.model.type.c_str(), problem.state_dim(), problem.control_dim(), problem.num_delays(),
      o.points, static_cast<unsigned long long>(o.seed), report.tolerance);
  return report.passed() ? kExitSuccess : kExitDerivativeMismatch;
}

}  // namespace ddpd::commands
