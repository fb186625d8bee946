#include "solve_command.hpp"

#include <spdlog/spdlog.h>

#include "config_loading.hpp"
#include "ddpd/io/memory_estimate.hpp"
#include "ddpd/io/problem_builder.hpp"
#include "ddpd/io/result_writer.hpp"
#include "exit_codes.hpp"
#include "progress_printer.hpp"

namespace ddpd::app {

void AddSolveCommand(CLI::App& app, SolveCommandOptions& o) {
  CLI::App* solve = app.add_subcommand("solve", "Solve a delayed optimal control problem");
  solve->add_option("config", o.config_path, "YAML problem spec")->required();
  solve->add_option("-o,--output", o.output_directory, "Output directory (overrides output.directory)");
  solve->add_option("--set", o.overrides, "Override a config key, e.g. --set model.delay=0.3 (repeatable)")
      ->type_name("KEY.PATH=VALUE");
  solve->add_option("--format", o.format, "Which files to write (overrides output.format)")
      ->check(CLI::IsMember({"json", "csv", "both"}));
  solve->add_flag("--no-timings", o.no_timings,
                  "Write solve_time_s and time_s as null / empty cells, so the files are byte-identical on every run");
  solve->add_flag("-q,--quiet", o.quiet, "No progress table or summary; errors only");
  solve->add_flag("-v,--verbose", o.verbose, "Also print the problem sizes and the resolved config");
  solve->add_option("--max-memory", o.max_memory, "Refuse a run estimated to need more memory (e.g. 8G; default: half of the machine's)");
  solve->callback([&o] { throw CLI::RuntimeError(RunSolve(o)); });
}

int RunSolve(const SolveCommandOptions& o) {
  io::ProblemConfig config;
  try {
    config = LoadConfigOrThrow(o.config_path, o.overrides);
  } catch (const io::ConfigError& e) {
    ReportConfigError(e, o.config_path);
    return kExitInvalidInput;
  }
  if (o.no_timings) config.output.timings = false;
  const std::string directory = o.output_directory.empty() ? config.output.directory : o.output_directory;
  const std::string format = o.format.empty() ? config.output.format : o.format;
  if (const std::string why = io::CheckOutputDirectory(directory, io::InputFiles(config)); !why.empty()) {
    spdlog::error("output: {}", why);
    return kExitInvalidInput;
  }
  Matrix initial_controls;
  try {
    initial_controls = io::BuildInitialControls(config);
  } catch (const io::ConfigError& e) {
    ReportConfigError(e, o.config_path);
    return kExitInvalidInput;
  }
  const Problem problem = io::BuildProblem(config);
  try {
    io::CheckMemoryBudget(io::EstimateSolveMemory(config, problem), o.max_memory, config.memory_limit, o.config_path);
  } catch (const io::ConfigError& e) {
    ReportConfigError(e, o.config_path);
    return kExitInvalidInput;
  }
  if (o.verbose) {
    spdlog::info("problem: n = {}, m = {}, k = {} (active blocks: {}), N = {}, dt = {}",
                 problem.state_dim(), problem.control_dim(), problem.num_delays(),
                 problem.dynamics->num_active(), problem.horizon, problem.time_step);
    spdlog::info("resolved config: {}", io::ToJson(config).dump());
  }

  Solver solver(problem, config.solver);
  const ProgressPrinter printer(stderr);
  if (!o.quiet) printer.Header();
  const SolveSummary summary = solver.Solve(initial_controls, [&](const IterationRecord& record) {
    if (!o.quiet) printer.Row(record);
  });
  if (summary.status == SolverStatus::kNoFiniteSolution) {
    spdlog::error("{}; nothing was written", summary.Message());
    return kExitNoSolution;
  }
  try {
    const io::WriteReport report = io::WriteSolveOutput({config, problem, summary, solver.trajectory(), solver.policy(),
                                                         solver.policy_matches_trajectory(), DDPD_VERSION},
                                                        directory, format);
    if (!report.warning.empty()) spdlog::warn("{}", report.warning);
  } catch (const io::OutputRefused& e) {
    spdlog::error("output: {}", e.what());
    return kExitInvalidInput;
  } catch (const std::exception& e) {
    spdlog::error("writing {}: {}", directory, e.what());
    return kExitInternalError;
  }
  if (!o.quiet) {
    spdlog::info("{}: J = {:.15g} (initial {:.15g}), solve time {:.4f} s", summary.Message(),
                 summary.final_cost, summary.initial_cost, summary.solve_time_s);
    spdlog::info("wrote {}/ ({})", directory, format == "both" ? "result.json and CSVs" : format);
  }
  return kExitSuccess;
}

}  // namespace ddpd::app
