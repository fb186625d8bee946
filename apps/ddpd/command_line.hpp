#pragma once
// The subcommands' flags (CLI11), one Add function per command of src/ddpd/commands/.

#include <CLI/CLI.hpp>

#include "ddpd/commands/bench_command.hpp"
#include "ddpd/commands/check_command.hpp"
#include "ddpd/commands/mpc_command.hpp"
#include "ddpd/commands/simulate_command.hpp"
#include "ddpd/commands/solve_command.hpp"
#include "ddpd/commands/sweep_command.hpp"
#include "ddpd/commands/train_command.hpp"

namespace ddpd::app {

using commands::BenchCommandOptions;
using commands::CheckCommandOptions;
using commands::MpcCommandOptions;
using commands::SimulateCommandOptions;
using commands::SolveCommandOptions;
using commands::SweepCommandOptions;
using commands::TrainCommandOptions;

void AddSolveCommand(CLI::App& app, SolveCommandOptions& options);
void AddSimulateCommand(CLI::App& app, SimulateCommandOptions& options);
void AddTrainCommand(CLI::App& app, TrainCommandOptions& options);
void AddBenchCommand(CLI::App& app, BenchCommandOptions& options);
void AddCheckCommand(CLI::App& app, CheckCommandOptions& options);
void AddMpcCommand(CLI::App& app, MpcCommandOptions& options);
void AddSweepCommand(CLI::App& app, SweepCommandOptions& options);

}  // namespace ddpd::app
