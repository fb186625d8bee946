// SPDX-License-Identifier: BSD-3-Clause
// The command line of ddpd: one CLI11 subcommand per library command (src/ddpd/commands/),
// each filling that command's options struct and running it; the exit code is stored in the
// caller's variable (CLI11 runs the one subcommand's callback last in parse, so nothing follows
// it). Not thrown out of parse: the first exception a static binary throws sorts every unwind
// table entry of the executable (libgcc's frame registry), about 2 ms for a normal run.

#include "command_line.hpp"

namespace ddpd::app {

void AddSolveCommand(CLI::App& app, SolveCommandOptions& o, int& exit_code) {
  CLI::App* solve = app.add_subcommand("solve", "Solve a delayed optimal control problem");
  solve->add_option("config", o.config_path, "YAML problem spec")->required();
  solve->add_option("-o,--output", o.output_directory,
                    "Output directory (overrides output.directory)");
  solve
      ->add_option("--set", o.overrides,
                   "Override a config key, e.g. --set model.delay=0.3 (repeatable)")
      ->type_name("KEY.PATH=VALUE");
  solve->add_option("--format", o.format, "Which files to write (overrides output.format)")
      ->check(CLI::IsMember({"json", "csv", "both"}));
  solve->add_flag("--no-timings", o.no_timings,
                  "Write solve_time_s and time_s as null / empty cells, so the files are "
                  "byte-identical on every run");
  CLI::Option* quiet =
      solve->add_flag("-q,--quiet", o.quiet, "No progress table or summary; errors only");
  solve->add_flag("-v,--verbose", o.verbose, "Also print the problem sizes and the resolved config")
      ->excludes(quiet);  // -q with -v is a usage error (exit 2)
  solve->add_option(
      "--max-memory", o.max_memory,
      "Refuse a run estimated to need more memory (e.g. 8G; default: half of the machine's)");
  solve->callback([&o, &exit_code] { exit_code = commands::RunSolve(o); });
}

void AddSimulateCommand(CLI::App& app, SimulateCommandOptions& o, int& exit_code) {
  CLI::App* sim = app.add_subcommand(
      "simulate", "Run a solved policy on a plant (the config's simulation: section), with noise");
  sim->add_option("config", o.config_path, "YAML problem spec with a simulation: section")
      ->required();
  sim->add_option("--policy", o.policy_path, "result.json written by ddpd solve")->required();
  sim->add_option("-o,--output", o.output_directory,
                  "Output directory (default <output.directory>_simulate)");
  sim->add_option("--set", o.overrides, "Override a config key (repeatable)")
      ->type_name("KEY.PATH=VALUE");
  // simulate writes no wall-clock field; the flag (recorded as output.timings in summary.json)
  // is accepted so that one set of options serves solve, simulate and train.
  sim->add_flag("--no-timings", o.no_timings,
                "Write no wall-clock fields (simulate writes none; as for solve)");
  CLI::Option* quiet = sim->add_flag("-q,--quiet", o.quiet, "Errors only");
  sim->add_flag("-v,--verbose", o.verbose, "Also print the resolved config")
      ->excludes(quiet);  // -q with -v is a usage error (exit 2)
  sim->add_option(
      "--max-memory", o.max_memory,
      "Refuse a run estimated to need more memory (e.g. 8G; default: half of the machine's)");
  sim->callback([&o, &exit_code] { exit_code = commands::RunSimulate(o); });
}

void AddMpcCommand(CLI::App& app, MpcCommandOptions& o, int& exit_code) {
  CLI::App* mpc = app.add_subcommand("mpc",
                                     "Receding-horizon control: re-solve from the plant's measured "
                                     "window every step (the config's mpc: section)");
  mpc->add_option("config", o.config_path,
                  "YAML problem spec (its mpc: section; every key has a default)")
      ->required();
  mpc->add_option("-o,--output", o.output_directory,
                  "Output directory (default <output.directory>_mpc)");
  mpc->add_option("--set", o.overrides,
                  "Override a config key, e.g. --set mpc.noise=0.05 (repeatable)")
      ->type_name("KEY.PATH=VALUE");
  mpc->add_flag(
      "--no-timings", o.no_timings,
      "Write solve times as empty cells / null, so the files are byte-identical on every run");
  CLI::Option* quiet =
      mpc->add_flag("-q,--quiet", o.quiet, "No progress lines or summary; errors only");
  mpc->add_flag("-v,--verbose", o.verbose, "Also print the resolved config")
      ->excludes(quiet);  // -q with -v is a usage error (exit 2)
  mpc->add_option(
      "--max-memory", o.max_memory,
      "Refuse a run estimated to need more memory (e.g. 8G; default: half of the machine's)");
  mpc->callback([&o, &exit_code] { exit_code = commands::RunMpc(o); });
}

void AddTrainCommand(CLI::App& app, TrainCommandOptions& o, int& exit_code) {
  CLI::App* train = app.add_subcommand(
      "train",
      "Train a delayed recurrent network on pendulum positions and write its weights file");
  train->add_option("config", o.config_path, "YAML training config")->required();
  train->add_option("-o,--output", o.weights_path,
                    "Weights file to write (overrides output.weights)");
  train
      ->add_option("--set", o.overrides,
                   "Override a config key, e.g. --set training.epochs=10 (repeatable)")
      ->type_name("KEY.PATH=VALUE");
  train->add_flag(
      "--no-timings", o.no_timings,
      "Write training.wall_time_s as null, so the weights file is byte-identical on every run");
  CLI::Option* quiet =
      train->add_flag("-q,--quiet", o.quiet, "No progress lines or summary; errors only");
  train
      ->add_flag("-v,--verbose", o.verbose, "Also print the resolved config and the data set sizes")
      ->excludes(quiet);  // -q with -v is a usage error (exit 2)
  train->add_option(
      "--max-memory", o.max_memory,
      "Refuse a run estimated to need more memory (e.g. 8G; default: half of the machine's)");
  train->callback([&o, &exit_code] { exit_code = commands::RunTrain(o); });
}

void AddBenchCommand(CLI::App& app, BenchCommandOptions& o, int& exit_code) {
  CLI::App* bench = app.add_subcommand("bench", "Time the solve of a problem, phase by phase");
  bench->add_option("config", o.config_path, "YAML problem spec")->required();
  bench->add_option("--repeat", o.repeat, "Number of timed solves (median reported)")
      ->check(CLI::Range(1, 100000));
  bench->add_option("--set", o.overrides, "Override a config key (repeatable)")
      ->type_name("KEY.PATH=VALUE");
  bench->add_option("--csv", o.csv_path,
                    "Also write one row per solve and the medians to this CSV");
  bench->add_option(
      "--max-memory", o.max_memory,
      "Refuse a run estimated to need more memory (e.g. 8G; default: half of the machine's)");
  bench->callback([&o, &exit_code] { exit_code = commands::RunBench(o); });
}

void AddCheckCommand(CLI::App& app, CheckCommandOptions& o, int& exit_code) {
  CLI::App* check = app.add_subcommand(
      "check", "Check the config's model and cost derivatives against central finite differences");
  check->add_option("config", o.config_path, "YAML problem spec")->required();
  check
      ->add_option("--points", o.points,
                   "Random perturbations of the initial rollout to check at (default 3)")
      ->check(CLI::Range(0, 1000));
  check->add_option("--seed", o.seed, "Seed of the perturbations (default 0)");
  check->add_option("--tolerance", o.tolerance, "Largest relative error that passes (default 1e-6)")
      ->check(CLI::PositiveNumber);
  check->add_option("--set", o.overrides, "Override a config key (repeatable)")
      ->type_name("KEY.PATH=VALUE");
  check->add_flag("-q,--quiet", o.quiet, "Only the verdict line");
  check->add_option(
      "--max-memory", o.max_memory,
      "Refuse a check estimated to need more memory (e.g. 8G; default: half of the machine's)");
  check->callback([&o, &exit_code] { exit_code = commands::RunCheck(o); });
}

void AddSweepCommand(CLI::App& app, SweepCommandOptions& o, int& exit_code) {
  CLI::App* sweep = app.add_subcommand(
      "sweep",
      "Solve a config for every value of one key, in one process, one result directory per value");
  sweep->add_option("config", o.config_path, "YAML problem spec")->required();
  sweep->add_option("--param", o.param, "The config key to sweep, e.g. model.delay")
      ->required()
      ->type_name("KEY.PATH");
  sweep
      ->add_option("--values", o.values,
                   "Comma-separated values (0,0.25,0.5) or a range START:STEP:STOP (0:0.05:1)")
      ->required()
      ->type_name("LIST|START:STEP:STOP");
  sweep
      ->add_option("-o,--output", o.output_directory,
                   "Directory receiving <key>_<value>/ per value and sweep.csv")
      ->required();
  sweep->add_flag("--warm", o.warm,
                  "Solve the values in the given order, each from the previous value's solution "
                  "(one at a time)");
  sweep->add_option("-j,--jobs", o.jobs, "Solves at once (default: every core; with --warm 1)")
      ->check(CLI::Range(1, 1024));
  sweep->add_option("--set", o.overrides, "Override a config key for every value (repeatable)")
      ->type_name("KEY.PATH=VALUE");
  sweep
      ->add_option("--format", o.format, "Which files to write per value (overrides output.format)")
      ->check(CLI::IsMember({"json", "csv", "both"}));
  sweep->add_flag(
      "--no-timings", o.no_timings,
      "Write every wall-clock field as null / an empty cell (byte-identical files on every run)");
  sweep->add_flag("-q,--quiet", o.quiet, "No progress lines; errors only");
  sweep->add_option("--max-memory", o.max_memory,
                    "Refuse a sweep estimated to need more memory (all solves at once; e.g. 8G)");
  sweep->callback([&o, &exit_code] { exit_code = commands::RunSweep(o); });
}

}  // namespace ddpd::app
