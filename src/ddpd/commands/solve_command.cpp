// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/commands/solve_command.hpp"

#include <spdlog/spdlog.h>

#include "ddpd/commands/config_loading.hpp"
#include "ddpd/commands/constraint_report.hpp"
#include "ddpd/commands/exit_codes.hpp"
#include "ddpd/commands/interrupt_notice.hpp"
#include "ddpd/commands/non_finite_report.hpp"
#include "ddpd/commands/progress_printer.hpp"
#include "ddpd/config/memory_estimate.hpp"
#include "ddpd/config/registry/problem_builder.hpp"
#include "ddpd/expr/expression_dynamics.hpp"
#include "ddpd/output/result_writer.hpp"

namespace ddpd::commands {

int RunSolve(const SolveCommandOptions& o) {
  io::ProblemConfig config;
  try {
    config = LoadConfigOrThrow(o.config_path, o.overrides);
  } catch (const io::ConfigError& e) {
    ReportConfigError(e, o.config_path);
    return kExitInvalidInput;
  }
  if (o.no_timings) config.output.timings = false;
  const std::string directory =
      o.output_directory.empty() ? config.output.directory : o.output_directory;
  const std::string format = o.format.empty() ? config.output.format : o.format;
  config.output.directory = directory;  // the recorded config says where and what was written
  config.output.format = format;
  if (const int code = CheckOutputDirectoryOrReport(directory, io::InputFiles(config));
      code != kExitSuccess)
    return code;
  Matrix initial_controls;
  try {
    initial_controls = io::BuildInitialControls(config);
  } catch (const io::ConfigError& e) {
    ReportConfigError(e, o.config_path);
    return kExitInvalidInput;
  }
  const Problem problem = io::BuildProblem(config);
  if (const int code = CheckSolveMemoryOrReport(config, problem, o.max_memory, o.config_path);
      code != kExitSuccess)
    return code;
  if (o.verbose) {
    spdlog::info("problem: n = {}, m = {}, k = {} (active blocks: {}), N = {}, dt = {}",
                 problem.state_dim(), problem.control_dim(), problem.num_delays(),
                 problem.dynamics->num_active(), problem.horizon, problem.time_step);
    spdlog::info("resolved config: {}", io::ToJson(config).dump());
  }

  if (problem.control_bounds.active()) {
    Matrix clipped = initial_controls;
    if (const int moved = problem.control_bounds.Clip(clipped); moved > 0)
      spdlog::warn(
          "initial_controls: {} of {} initial control values lie outside constraints.control "
          "and were clipped into the box",
          moved, clipped.size());
  }
  Solver solver(problem, config.solver);
  const bool constrained = !problem.constraints.empty();
  const ProgressPrinter printer(stderr, constrained);
  if (!o.quiet) printer.Header();
  SolveSummary summary = solver.Solve(initial_controls, [&](const IterationRecord& record) {
    if (!o.quiet) printer.Row(record);
  });
  if (const auto* expression =
          dynamic_cast<const expr::ExpressionDynamics*>(problem.dynamics.get()))
    summary.model_warnings = expression->ClampedDelayWarnings(
        solver.trajectory().states, solver.trajectory().controls, problem.time_step);
  if (summary.status == SolverStatus::kNoFiniteSolution) {
    const int c = summary.worst_constraint;
    if (c >= 0 && c < static_cast<int>(problem.constraints.size()))
      spdlog::error(
          "{}: constraint '{}' is not finite at step {} of the initial rollout "
          "(its states are); nothing was written",
          summary.Message(), problem.constraints[c].name, summary.worst_constraint_step);
    else
      spdlog::error("{}; nothing was written", summary.Message());
    return kExitNoSolution;
  }
  if (!SolutionFinite(solver.trajectory(), solver.policy())) {
    spdlog::error("{}; nothing was written",
                  NonFiniteMessage(o.config_path, config, problem, solver.trajectory()));
    return kExitNoSolution;
  }
  if (const int written = WriteAndReport(directory,
                                         [&] {
                                           return io::WriteSolveOutput(
                                               {config, problem, summary, solver.trajectory(),
                                                solver.policy(), solver.policy_matches_trajectory(),
                                                DDPD_VERSION, solver.constraints()},
                                               directory, format);
                                         });
      written != kExitSuccess)
    return written;
  // Warnings are printed even with --quiet: they say what the result cannot be trusted for.
  for (const std::string& warning : summary.Warnings()) spdlog::warn("{}", warning);
  if (!o.quiet) {
    spdlog::info("{}: J = {:.15g} (initial {:.15g}), solve time {:.4f} s", summary.Message(),
                 summary.final_cost, summary.initial_cost, summary.solve_time_s);
    spdlog::info("stationarity {:.3g} (exact projected gradient of {} / (1 + |J|))",
                 summary.stationarity,
                 problem.constraints.empty() ? "J" : "the Lagrangian J + sum lambda g");
    if (problem.control_bounds.active())
      spdlog::info("control bounds: {} active (step, control) pairs", summary.active_bounds);
    if (constrained)
      spdlog::info("{}", ConstraintInfoLine(problem, summary, solver.constraints(),
                                            config.solver.constraints));
    spdlog::info("wrote {}/ ({})", directory, format == "both" ? "result.json and CSVs" : format);
  }
  if (summary.status == SolverStatus::kInfeasible) {
    // Even with --quiet: the written result does not satisfy the constraints.
    spdlog::error("{}; the result was written",
                  InfeasibleMessage(problem, summary, config.solver.constraints));
    return kExitNotConverged;
  }
  if (summary.status != SolverStatus::kConverged) {
    if (o.quiet) spdlog::warn("{}", summary.Message());
    return kExitNotConverged;
  }
  return kExitSuccess;
}

}  // namespace ddpd::commands
