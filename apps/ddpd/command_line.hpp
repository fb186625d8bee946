// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The subcommands' flags (CLI11), one Add function per command of src/ddpd/commands/; the
// command that runs stores its exit code in exit_code.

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

void AddSolveCommand(CLI::App& app, SolveCommandOptions& options, int& exit_code);
void AddSimulateCommand(CLI::App& app, SimulateCommandOptions& options, int& exit_code);
void AddTrainCommand(CLI::App& app, TrainCommandOptions& options, int& exit_code);
void AddBenchCommand(CLI::App& app, BenchCommandOptions& options, int& exit_code);
void AddCheckCommand(CLI::App& app, CheckCommandOptions& options, int& exit_code);
void AddMpcCommand(CLI::App& app, MpcCommandOptions& options, int& exit_code);
void AddSweepCommand(CLI::App& app, SweepCommandOptions& options, int& exit_code);

}  // namespace ddpd::app
