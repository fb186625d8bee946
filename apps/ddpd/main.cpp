// SPDX-License-Identifier: BSD-3-Clause
// ddpd: trajectory optimisation for time-delayed systems (Delayed DDP).
// A table of subcommands; each parses its options, reads, calls the library and writes.

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdlib>
#include <functional>
#include <iterator>
#include <string>
#include <utility>

#include "command_line.hpp"
#include "ddpd/commands/exit_codes.hpp"
#include "ddpd/commands/interrupt_notice.hpp"
#include "ddpd/formats/input_file.hpp"
#include "heap_prefault.hpp"

int main(int argc, char** argv) {
  // Before anything allocates: parsing, the solver's workspaces and the writers then find the
  // heap mapped (heap_prefault.hpp has the measurements). DDPD_PREFAULT_KB=0 turns it off.
  const char* prefault_kb = std::getenv("DDPD_PREFAULT_KB");
  ddpd::app::PrefaultHeap((prefault_kb ? std::strtoul(prefault_kb, nullptr, 10) : 512) << 10);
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
  ddpd::app::SolveCommandOptions solve;
  ddpd::app::SimulateCommandOptions simulate;
  ddpd::app::BenchCommandOptions bench;
  ddpd::app::CheckCommandOptions check;
  ddpd::app::MpcCommandOptions mpc;
  ddpd::app::SweepCommandOptions sweep;
  ddpd::app::TrainCommandOptions train;
  using namespace ddpd::app;
  const std::pair<const char*, std::function<void()>> commands[] = {
      {"solve", [&] { AddSolveCommand(app, solve, exit_code); }},
      {"simulate", [&] { AddSimulateCommand(app, simulate, exit_code); }},
      {"bench", [&] { AddBenchCommand(app, bench, exit_code); }},
      {"check", [&] { AddCheckCommand(app, check, exit_code); }},
      {"mpc", [&] { AddMpcCommand(app, mpc, exit_code); }},
      {"sweep", [&] { AddSweepCommand(app, sweep, exit_code); }},
      {"train", [&] { AddTrainCommand(app, train, exit_code); }},
  };
  const std::string first = argc > 1 ? argv[1] : "";
  const bool named = std::any_of(std::begin(commands), std::end(commands),
                                 [&](const auto& command) { return first == command.first; });
  for (const auto& [name, add] : commands)
    if (!named || first == name) add();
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
  } catch (const ddpd::io::InputIoError& e) {
    // The system failed while reading an input (out of descriptors, memory, a device error):
    // no bug of ddpd's and no bad input, but exit 1 all the same.
    spdlog::error("{}", e.what());
    return ddpd::commands::kExitInternalError;
  } catch (const std::exception& e) {
    spdlog::error("internal error: {}", e.what());
    return ddpd::commands::kExitInternalError;
  }
  return exit_code;
}
