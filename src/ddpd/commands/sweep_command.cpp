// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/commands/sweep_command.hpp"

#include <signal.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <deque>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>

#include "ddpd/commands/config_loading.hpp"
#include "ddpd/commands/non_finite_report.hpp"
#include "ddpd/config/sweep_values.hpp"
#include "ddpd/core/parallel_for.hpp"
#include "ddpd/formats/csv_field.hpp"
#include "ddpd/formats/number_format.hpp"
#include "ddpd/output/output_file.hpp"
#include "ddpd/output/result_writer.hpp"

namespace ddpd::commands {
namespace {

namespace fs = std::filesystem;

constexpr const char* kSweepHeader = "value,status,J,iterations,time_s,directory\n";

// One value of the sweep: its config (with the value applied) and what its solve gave.
struct ValueRun {
  std::string value;
  std::string directory;  // DIR/<name>, as recorded in its result.json
  io::ProblemConfig config;
  Matrix initial_controls;
  std::optional<Problem> problem;
  SolveSummary summary;
  bool solved = false;  // a finite solution was written
  int exit_code = kExitSuccess;
};

// What a worker hands to the main thread, which alone writes (and so alone takes interrupts
// while writing: output/deferred_signals.hpp).
struct Solution {
  size_t index = 0;
  SolveSummary summary;
  Trajectory trajectory;
  Policy policy;
  bool policy_matches = false;
  std::string error;  // an exception of the solve, if any
};

Solution SolveValue(size_t index, const ValueRun& run) {
  Solution s;
  s.index = index;
  try {
    Solver solver(*run.problem, run.config.solver);
    s.summary = solver.Solve(run.initial_controls);
    if (s.summary.status != SolverStatus::kNoFiniteSolution) {
      s.trajectory = solver.trajectory();
      s.policy = solver.policy();
      s.policy_matches = solver.policy_matches_trajectory();
    }
  } catch (const std::exception& e) {
    s.error = e.what();
  }
  return s;
}

std::string Join(const std::string& directory, const std::string& name) {
  std::string base = directory;
  while (base.size() > 1 && base.back() == '/') base.pop_back();
  return base + "/" + name;
}

// Writes one value's result (main thread); its exit code and a progress line.
void WriteValue(ValueRun& run, const Solution& s, const std::string& format, bool quiet) {
  run.summary = s.summary;
  if (!s.error.empty()) {
    spdlog::error("{}: {}", run.directory, s.error);
    run.exit_code = kExitInternalError;
    return;
  }
  if (s.summary.status == SolverStatus::kNoFiniteSolution) {
    spdlog::error("{}: {}; nothing was written for this value", run.directory, s.summary.Message());
    run.exit_code = kExitNoSolution;
    return;
  }
  if (!SolutionFinite(s.trajectory, s.policy)) {
    spdlog::error("{}; nothing was written for this value",
                  NonFiniteMessage(run.directory, run.config, *run.problem, s.trajectory));
    run.exit_code = kExitNoSolution;
    return;
  }
  run.exit_code = WriteAndReport(run.directory, [&] {
    return io::WriteSolveOutput({run.config, *run.problem, s.summary, s.trajectory, s.policy,
                                 s.policy_matches, DDPD_VERSION},
                                run.directory, format);
  });
  run.solved = run.exit_code == kExitSuccess;
  if (run.solved && !quiet)
    spdlog::info("{}: {}, J = {:.15g}, {} iterations", run.directory, ToString(s.summary.status),
                 s.summary.final_cost, s.summary.iterations);
}

std::string SweepCsv(const std::vector<ValueRun>& runs, bool timings) {
  std::string out = kSweepHeader;
  for (const auto& run : runs) {
    // The directory is the user's path: it may hold a comma, a quote or a newline.
    out += io::CsvField(run.value) + "," + io::CsvField(ToString(run.summary.status)) + ",";
    if (run.solved) io::AppendNumber(out, run.summary.final_cost);
    out += "," + std::to_string(run.summary.iterations) + ",";
    if (timings && run.solved) io::AppendNumber(out, run.summary.solve_time_s);
    out += "," + (run.solved ? io::CsvField(run.directory) : std::string()) + "\n";
  }
  return out;
}

// Solves every run on `jobs` threads; the calling thread writes each result as it comes.
void SolveInParallel(std::vector<ValueRun>& runs, int jobs, const std::string& format, bool quiet) {
  std::atomic<size_t> next{0};
  std::mutex mutex;
  std::condition_variable ready;
  std::deque<Solution> done;
  bool solver_failed = false;  // then the writer stops waiting for the rest
  const auto solve_some = [&] {
    sigset_t held, previous;  // interrupts go to the writer, which holds them back while writing
    sigemptyset(&held);
    sigaddset(&held, SIGINT);
    sigaddset(&held, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &held, &previous);
    try {
      for (size_t i; (i = next++) < runs.size();) {
        Solution s = SolveValue(i, runs[i]);
        const std::lock_guard<std::mutex> lock(mutex);
        done.push_back(std::move(s));
        ready.notify_one();
      }
    } catch (...) {
      const std::lock_guard<std::mutex> lock(mutex);
      solver_failed = true;
      ready.notify_one();
      pthread_sigmask(SIG_SETMASK, &previous, nullptr);
      throw;
    }
    // On the writer's own thread when the system refused a solver thread.
    pthread_sigmask(SIG_SETMASK, &previous, nullptr);
  };
  const auto write_all = [&] {
    for (size_t written = 0; written < runs.size(); ++written) {
      Solution s;
      {
        std::unique_lock<std::mutex> lock(mutex);
        ready.wait(lock, [&] { return !done.empty() || solver_failed; });
        if (done.empty()) return;
        s = std::move(done.front());
        done.pop_front();
      }
      WriteValue(runs[s.index], s, format, quiet);
    }
  };
  // Worker 0, the writer, is the calling thread.
  RunWorkers(jobs + 1, [&](int w) {
    if (w == 0)
      write_all();
    else
      solve_some();
  });
}

// --warm: one after another, each from the controls of the last solved value.
void SolveWarm(std::vector<ValueRun>& runs, const std::string& format, bool quiet) {
  std::optional<Matrix> previous_controls;
  std::string previous_directory;
  for (size_t i = 0; i < runs.size(); ++i) {
    ValueRun& run = runs[i];
    if (previous_controls) {  // as `--set initial_controls.file=PREVIOUS/trajectory.csv`
      run.initial_controls = *previous_controls;
      run.config.initial_controls = {
          io::InitialControlsConfig::Kind::kFile, {}, previous_directory + "/trajectory.csv"};
    }
    const Solution s = SolveValue(i, run);
    WriteValue(run, s, format, quiet);
    if (run.solved) previous_controls = s.trajectory.controls, previous_directory = run.directory;
  }
}

}  // namespace

int RunSweep(const SweepCommandOptions& o) {
  std::vector<std::string> values;
  std::vector<io::Override> overrides;
  std::string text;
  try {
    values = io::ParseSweepValues(o.values);
    for (const auto& override_text : o.overrides)
      overrides.push_back(io::ParseOverride(override_text));
    io::ParseOverride(o.param + "=0");  // the key path itself: a malformed one is reported here
    text = io::ReadConfigText(o.config_path);
  } catch (const io::ConfigError& e) {
    ReportConfigError(e, o.config_path);
    return kExitInvalidInput;
  }
  if (o.param == "output" || o.param.rfind("output.", 0) == 0) {
    spdlog::error(
        "--param {}: the sweep chooses each value's output (DIR/<name>_<value>/); sweep another "
        "key",
        o.param);
    return kExitInvalidInput;
  }

  // Every value's config, read and checked before anything is solved.
  std::vector<ValueRun> runs(values.size());
  bool bad = false;
  for (size_t i = 0; i < values.size(); ++i) {
    ValueRun& run = runs[i];
    run.value = values[i];
    run.directory = Join(o.output_directory, io::SweepDirectoryName(o.param, run.value));
    std::vector<io::Override> with_value = overrides;
    with_value.push_back(io::ParseOverride(o.param + "=" + run.value));
    with_value.back().text = "--values " + run.value + " (--param " + o.param + ")";
    try {
      run.config = io::ParseProblemConfig(text, o.config_path, with_value);
      run.initial_controls = io::BuildInitialControls(run.config);
    } catch (const io::ConfigError& e) {
      for (const auto& issue : e.issues()) spdlog::error("{}", issue.ToString());
      bad = true;
      continue;
    }
    if (o.no_timings) run.config.output.timings = false;
    if (!o.format.empty()) run.config.output.format = o.format;
    run.config.output.directory = run.directory;
  }
  if (bad) {
    spdlog::error("{}: the sweep's configs have problems (above); nothing was solved or written",
                  o.config_path);
    return kExitInvalidInput;
  }
  const std::string format = runs.front().config.output.format;
  if (o.warm && format == "json") {
    spdlog::error(
        "--warm starts each value from the previous value's trajectory.csv, which --format json "
        "does not write; use --format both or csv");
    return kExitInvalidInput;
  }

  // Where the results go: DIR is a plain directory (not itself a result), each value's
  // directory and sweep.csv replaceable by the rules of solve.
  const std::string csv_path = Join(o.output_directory, "sweep.csv");
  const auto is_sweep_csv = [](const std::string& prefix) {
    return prefix.rfind(kSweepHeader, 0) == 0;
  };
  const auto check_csv = [&] {
    return io::CheckOutputFile(csv_path, is_sweep_csv, "a ddpd sweep table",
                               io::InputFiles(runs.front().config));
  };
  {
    std::error_code error;
    const fs::path dir =
        o.output_directory.empty() ? fs::path() : io::ResolveOutputPath(o.output_directory);
    const fs::file_status status = fs::symlink_status(dir, error);
    std::string why;
    if (o.output_directory.empty())
      why = "no output directory (-o DIR)";
    else if (fs::exists(status) && !fs::is_directory(fs::status(dir, error)))
      why = o.output_directory + " exists and is not a directory";
    else if (fs::exists(fs::symlink_status(dir / io::kManifestName, error)))
      why = o.output_directory +
            " is a ddpd result directory; a sweep writes one directory per value into DIR, "
            "so choose another (-o DIR)";
    if (why.empty()) why = check_csv();
    for (size_t i = 0; i < runs.size() && why.empty(); ++i)
      why = io::CheckOutputDirectory(runs[i].directory, io::InputFiles(runs[i].config));
    if (!why.empty()) {
      spdlog::error("output: {}", why);
      return kExitInvalidInput;
    }
  }

  const int jobs = o.warm ? 1 : WorkerCount(o.jobs, static_cast<int>(runs.size()));
  io::MemoryEstimate largest;
  for (auto& run : runs) {
    run.problem.emplace(io::BuildProblem(run.config));
    const io::MemoryEstimate estimate = io::EstimateSolveMemory(run.config, *run.problem);
    if (estimate.bytes > largest.bytes) largest = estimate;
  }
  largest.bytes *= jobs;  // that many solves at once
  if (jobs > 1) largest.what = "sweep (" + std::to_string(jobs) + " solves at once, -j)";
  if (const int code = CheckMemoryOrReport([&] { return largest; }, o.max_memory,
                                           runs.front().config.memory_limit, o.config_path);
      code != kExitSuccess)
    return code;

  if (o.warm)
    SolveWarm(runs, format, o.quiet);
  else
    SolveInParallel(runs, jobs, format, o.quiet);

  // sweep.csv last, in the order of the values, whatever order they finished in.
  std::error_code error;
  fs::create_directories(o.output_directory, error);
  try {
    io::WriteFileAtomically(csv_path, SweepCsv(runs, runs.front().config.output.timings),
                            check_csv);
  } catch (const io::OutputRefused& e) {
    spdlog::error("output: {} (checked again before replacing)", e.what());
    return kExitInvalidInput;
  } catch (const std::exception& e) {
    spdlog::error("cannot write {}: {}", csv_path, e.what());
    return kExitInternalError;
  }
  // The most serious outcome of any value: a refused output, then an I/O failure, then a value
  // without a finite solution (the others are written either way).
  int worst = kExitSuccess;
  for (const int code : {kExitInvalidInput, kExitInternalError, kExitNoSolution})
    if (worst == kExitSuccess && std::any_of(runs.begin(), runs.end(), [&](const ValueRun& r) {
          return r.exit_code == code;
        }))
      worst = code;
  const auto solved =
      std::count_if(runs.begin(), runs.end(), [](const ValueRun& r) { return r.solved; });
  if (worst != kExitSuccess)
    spdlog::warn("wrote {} ({} of {} values solved)", csv_path, solved, runs.size());
  else if (!o.quiet)
    spdlog::info("wrote {} ({} of {} values solved)", csv_path, solved, runs.size());
  return worst;
}

}  // namespace ddpd::commands
