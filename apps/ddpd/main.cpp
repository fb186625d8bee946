// ddpd: trajectory optimisation for time-delayed systems (Delayed DDP).
// A table of subcommands; each parses its options, reads, calls the library and writes.

#include <algorithm>
#include <iterator>
#include <string>

#include <CLI/CLI.hpp>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "command_line.hpp"
#include "ddpd/commands/exit_codes.hpp"
#include "ddpd/commands/interrupt_notice.hpp"

int main(int argc, char** argv) {
  auto logger = spdlog::stderr_color_st("ddpd");
  logger->set_pattern("%^%l%$: %v");
  spdlog::set_default_logger(logger);
  ddpd::commands::InstallInterruptNotice();

  CLI::App app{"ddpd: Delayed Differential Dynamic Programming for time-delayed systems"};
  app.set_version_flag("--version", std::string("ddpd ") + DDPD_VERSION);
  app.require_subcommand(1);
  int exit_code = ddpd::commands::kExitSuccess;  // set by the subcommand that runs
  // When the first argument names a subcommand only that one's flags are set up (CLI11 builds
  // every option of seven subcommands in about half a millisecond, a tenth of a small solve's
  // whole process); anything else (--help, --version, a typo, nothing) gets the whole table, so
  // its messages list every command. A subcommand's own help and errors are the same either way.
  const std::string first = argc > 1 ? argv[1] : "";
  constexpr const char* kCommands[] = {"solve", "simulate", "bench", "check", "mpc", "sweep", "train"};
  const bool named = std::find(std::begin(kCommands), std::end(kCommands), first) != std::end(kCommands);
  const auto wanted = [&](const char* name) { return !named || first == name; };
  ddpd::app::SolveCommandOptions solve;
  if (wanted("solve")) ddpd::app::AddSolveCommand(app, solve, exit_code);
  ddpd::app::SimulateCommandOptions simulate;
  if (wanted("simulate")) ddpd::app::AddSimulateCommand(app, simulate, exit_code);
  ddpd::app::BenchCommandOptions bench;
  if (wanted("bench")) ddpd::app::AddBenchCommand(app, bench, exit_code);
  ddpd::app::CheckCommandOptions check;
  if (wanted("check")) ddpd::app::AddCheckCommand(app, check, exit_code);
  ddpd::app::MpcCommandOptions mpc;
  if (wanted("mpc")) ddpd::app::AddMpcCommand(app, mpc, exit_code);
  ddpd::app::SweepCommandOptions sweep;
  if (wanted("sweep")) ddpd::app::AddSweepCommand(app, sweep, exit_code);
  ddpd::app::TrainCommandOptions train;
  if (wanted("train")) ddpd::app::AddTrainCommand(app, train, exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return ddpd::commands::kExitInvalidInput;
  } catch (const std::exception& e) {
    spdlog::error("internal error: {}", e.what());
    return ddpd::commands::kExitInternalError;
  }
  return exit_code;
}
