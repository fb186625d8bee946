// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/commands/sweep_command.hpp"

#include <signal.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <deque>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>

#include "ddpd/commands/config_loading.hpp"
#include "ddpd/commands/constraint_report.hpp"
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

// What became of a value, for its row in sweep.csv and the exit code.
enum class Outcome {
  kWritten,     // a finite solution was written: the solver's status
  kNoSolution,  // no finite solution: nothing written
  kNotWritten,  // solved, but its directory could not be written (refused or an I/O failure)
  kFailed,      // the solve itself failed (e.g. out of memory)
};

// One value of the sweep: its config (with the value applied) and what became of it. The problem
// and the initial controls are built when the value is solved and dropped once it is written, so
// that a sweep holds about as many problems as it solves at once.
struct ValueRun {
  std::string value;
  std::string directory;  // DIR/<name>, as recorded in its result.json
  io::ProblemConfig config;
  SolverStatus status = SolverStatus::kNoFiniteSolution;
  double final_cost = 0, solve_time_s = 0;
  int iterations = 0;
  Outcome outcome = Outcome::kFailed;
  int exit_code = kExitInternalError;
};

// What a worker hands to the main thread, which alone writes (and so alone takes interrupts
// while writing: output/deferred_signals.hpp).
struct Solution {
  size_t index = 0;
  std::optional<Problem> problem;
  SolveSummary summary;
  Trajectory trajectory;
  Policy policy;
  bool policy_matches = false;
  std::optional<ConstraintTable> constraints;  // Solver::constraints(), with constraints
  std::string error;                           // an exception of the solve, if any
};

// The previous value's controls for a problem of horizon N (--warm): its first N controls, or
// all of them followed by its last control repeated up to N.
Matrix FitControls(const Matrix& previous, int horizon) {
  if (previous.cols() == horizon || previous.cols() == 0) return previous;
  Matrix fitted(previous.rows(), horizon);
  const Eigen::Index kept = std::min<Eigen::Index>(previous.cols(), horizon);
  fitted.leftCols(kept) = previous.leftCols(kept);
  for (Eigen::Index i = kept; i < horizon; ++i) fitted.col(i) = previous.col(kept - 1);
  return fitted;
}

// Builds the value's problem and solves it, from warm (--warm: the previous value's controls)
// or from the config's initial controls.
Solution SolveValue(size_t index, const ValueRun& run, const Matrix* warm) {
  Solution s;
  s.index = index;
  try {
    s.problem.emplace(io::BuildProblem(run.config));
    const Matrix initial_controls =
        warm ? FitControls(*warm, s.problem->horizon) : io::BuildInitialControls(run.config);
    Solver solver(*s.problem, run.config.solver);
    s.summary = solver.Solve(initial_controls);
    if (s.summary.status != SolverStatus::kNoFiniteSolution) {
      s.trajectory = solver.trajectory();
      s.policy = solver.policy();
      s.policy_matches = solver.policy_matches_trajectory();
      if (const ConstraintTable* table = solver.constraints()) s.constraints = *table;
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

// Writes one value's result (main thread); its outcome, exit code and a progress line.
void WriteValue(ValueRun& run, const Solution& s, const std::string& format, bool quiet) {
  run.status = s.summary.status;
  run.final_cost = s.summary.final_cost;
  run.solve_time_s = s.summary.solve_time_s;
  run.iterations = s.summary.iterations;
  if (!s.error.empty()) {
    spdlog::error("{}: {}", run.directory, s.error);
    run.outcome = Outcome::kFailed;
    run.exit_code = kExitInternalError;
    return;
  }
  if (s.summary.status == SolverStatus::kNoFiniteSolution) {
    spdlog::error("{}: {}; nothing was written for this value", run.directory, s.summary.Message());
    run.outcome = Outcome::kNoSolution;
    run.exit_code = kExitNoSolution;
    return;
  }
  if (!SolutionFinite(s.trajectory, s.policy)) {
    spdlog::error("{}; nothing was written for this value",
                  NonFiniteMessage(run.directory, run.config, *s.problem, s.trajectory));
    run.status = SolverStatus::kNoFiniteSolution;
    run.outcome = Outcome::kNoSolution;
    run.exit_code = kExitNoSolution;
    return;
  }
  run.exit_code = WriteAndReport(run.directory, [&] {
    return io::WriteSolveOutput(
        {run.config, *s.problem, s.summary, s.trajectory, s.policy, s.policy_matches, DDPD_VERSION,
         s.constraints ? &*s.constraints : nullptr},
        run.directory, format);
  });
  if (run.exit_code != kExitSuccess) {
    run.outcome = Outcome::kNotWritten;
    return;
  }
  run.outcome = Outcome::kWritten;
  if (s.summary.status != SolverStatus::kConverged) run.exit_code = kExitNotConverged;
  if (s.summary.status == SolverStatus::kInfeasible)  // even with --quiet, as solve
    spdlog::error("{}: {}", run.directory,
                  InfeasibleMessage(*s.problem, s.summary, run.config.solver.constraints));
  if (!quiet)
    spdlog::info("{}: {}, J = {:.15g}, {} iterations", run.directory, ToString(s.summary.status),
                 s.summary.final_cost, s.summary.iterations);
}

std::string StatusText(const ValueRun& run) {
  switch (run.outcome) {
    case Outcome::kWritten:
    case Outcome::kNoSolution:
      return ToString(run.status);
    case Outcome::kNotWritten:
      return "not_written";
    case Outcome::kFailed:
      break;
  }
  return "failed";
}

std::string SweepCsv(const std::vector<ValueRun>& runs, bool timings) {
  std::string out = kSweepHeader;
  for (const auto& run : runs) {
    const bool written = run.outcome == Outcome::kWritten;
    // The directory is the user's path: it may hold a comma, a quote or a newline.
    out += io::CsvField(run.value) + "," + io::CsvField(StatusText(run)) + ",";
    if (written) io::AppendNumber(out, run.final_cost);
    out += "," + std::to_string(run.iterations) + ",";
    if (timings && written) io::AppendNumber(out, run.solve_time_s);
    out += "," + (written ? io::CsvField(run.directory) : std::string()) + "\n";
  }
  return out;
}

// Solves every run on `jobs` threads; the calling thread writes each result as it comes. A
// worker starts a value only while fewer than jobs + 1 values are solved or waiting to be
// written, so that at most that many problems and solutions are held at once.
void SolveInParallel(std::vector<ValueRun>& runs, int jobs, const std::string& format, bool quiet) {
  std::atomic<size_t> next{0};
  std::mutex mutex;
  std::condition_variable ready, room;
  std::deque<Solution> done;
  size_t in_flight = 0;        // values being solved, waiting or being written
  bool solver_failed = false;  // then the writer stops waiting for the rest
  const auto solve_some = [&] {
    sigset_t held, previous;  // interrupts go to the writer, which holds them back while writing
    sigemptyset(&held);
    sigaddset(&held, SIGINT);
    sigaddset(&held, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &held, &previous);
    try {
      for (;;) {
        {
          std::unique_lock<std::mutex> lock(mutex);
          room.wait(lock,
                    [&] { return in_flight < static_cast<size_t>(jobs) + 1 || solver_failed; });
          if (solver_failed) break;
          ++in_flight;
        }
        const size_t i = next++;
        if (i >= runs.size()) {
          const std::lock_guard<std::mutex> lock(mutex);
          --in_flight;
          room.notify_all();
          break;
        }
        Solution s = SolveValue(i, runs[i], nullptr);
        const std::lock_guard<std::mutex> lock(mutex);
        done.push_back(std::move(s));
        ready.notify_one();
      }
    } catch (...) {
      const std::lock_guard<std::mutex> lock(mutex);
      solver_failed = true;
      ready.notify_one();
      room.notify_all();
      pthread_sigmask(SIG_SETMASK, &previous, nullptr);
      throw;
    }
    // On the writer's own thread when the system refused a solver thread.
    pthread_sigmask(SIG_SETMASK, &previous, nullptr);
  };
  const auto write_all = [&] {
    for (size_t written = 0; written < runs.size(); ++written) {
      std::optional<Solution> s;
      {
        std::unique_lock<std::mutex> lock(mutex);
        ready.wait(lock, [&] { return !done.empty() || solver_failed; });
        if (done.empty()) return;
        s.emplace(std::move(done.front()));
        done.pop_front();
      }
      WriteValue(runs[s->index], *s, format, quiet);
      s.reset();  // its problem and solution are freed before another value may start
      const std::lock_guard<std::mutex> lock(mutex);
      --in_flight;
      room.notify_one();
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

// --warm: one after another, each from the controls of the last written value (cut or padded
// to its horizon: FitControls).
void SolveWarm(std::vector<ValueRun>& runs, const std::string& format, bool quiet) {
  std::optional<Matrix> previous_controls;
  std::string previous_directory;
  for (size_t i = 0; i < runs.size(); ++i) {
    ValueRun& run = runs[i];
    if (previous_controls)  // as `--set initial_controls.file=PREVIOUS/trajectory.csv`
      run.config.initial_controls = {
          io::InitialControlsConfig::Kind::kFile, {}, previous_directory + "/trajectory.csv"};
    const Solution s = SolveValue(i, run, previous_controls ? &*previous_controls : nullptr);
    WriteValue(run, s, format, quiet);
    if (run.outcome == Outcome::kWritten)
      previous_controls = s.trajectory.controls, previous_directory = run.directory;
  }
}

// Removes at scope exit the directories the sweep made for DIR (DIR and its missing parents,
// up to `top`), each only if it is empty then: the sweep was refused before writing anything.
struct RemoveIfEmpty {
  fs::path directory, top;
  ~RemoveIfEmpty() {
    if (directory.empty()) return;
    for (fs::path d = directory; ::rmdir(d.c_str()) == 0 && d != top && d.has_parent_path();
         d = d.parent_path()) {
    }
  }
};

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
  if (o.param == "limits" || o.param.rfind("limits.", 0) == 0) {
    spdlog::error(
        "--param {}: the memory budget is the whole sweep's, not one value's; give it once with "
        "--max-memory SIZE or --set limits.memory=SIZE, and sweep another key",
        o.param);
    return kExitInvalidInput;
  }

  // Every value's config, read and checked before anything is solved (its initial controls are
  // built here to check them and its problem for the memory estimate below, both dropped and
  // built again when the value is solved).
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
      io::BuildInitialControls(run.config);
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
  fs::path dir;
  {
    std::error_code error;
    std::string why;
    if (o.output_directory.empty()) {
      why = "no output directory (-o DIR)";
    } else {
      dir = io::ResolveOutputPath(o.output_directory);
      const fs::file_status status = fs::symlink_status(dir, error);
      if (fs::exists(status) && !fs::is_directory(fs::status(dir, error)))
        why = o.output_directory + " exists and is not a directory";
      else if (fs::exists(fs::symlink_status(dir / io::kManifestName, error)))
        why = o.output_directory +
              " is a ddpd result directory; a sweep writes one directory per value into DIR, "
              "so choose another (-o DIR)";
    }
    if (!why.empty()) {
      spdlog::error("output: {}", why);
      return kExitInvalidInput;
    }
  }

  // DIR is the sweep's until it ends: a second sweep into it is refused (naming this one), so
  // that sweep.csv is written by the run that wrote the directories it describes. DIR is made
  // for the lock and removed again if the sweep is refused before it writes anything.
  RemoveIfEmpty made;
  std::optional<io::SweepLock> lock;
  try {
    std::error_code error;
    if (!fs::exists(dir, error)) {
      fs::path top = dir;  // the outermost directory that does not exist yet
      while (top.has_parent_path() && top.parent_path() != top &&
             !fs::exists(top.parent_path(), error))
        top = top.parent_path();
      fs::create_directories(dir);
      made.directory = dir, made.top = top;
    }
    lock.emplace(dir);
  } catch (const io::OutputRefused& e) {
    spdlog::error("output: {}", e.what());
    return kExitInvalidInput;
  } catch (const std::exception& e) {
    spdlog::error("cannot lock {}: {}", o.output_directory, e.what());
    return kExitInternalError;
  }

  // Every target, checked while DIR is locked.
  try {
    std::string why = check_csv();
    for (size_t i = 0; i < runs.size() && why.empty(); ++i)
      why = io::CheckOutputDirectory(runs[i].directory, io::InputFiles(runs[i].config));
    if (!why.empty()) {
      spdlog::error("output: {}", why);
      return kExitInvalidInput;
    }
  } catch (const std::exception& e) {
    spdlog::error("output: {}", e.what());
    return kExitInternalError;
  }

  // The memory of jobs solves at once, each value's problem built for its estimate and dropped.
  const int jobs = o.warm ? 1 : WorkerCount(o.jobs, static_cast<int>(runs.size()));
  io::MemoryEstimate largest;
  try {
    for (auto& run : runs) {
      const io::MemoryEstimate estimate =
          io::EstimateSolveMemory(run.config, io::BuildProblem(run.config));
      if (estimate.bytes > largest.bytes) largest = estimate;
    }
  } catch (const io::ConfigError& e) {
    ReportConfigError(e, o.config_path);
    return kExitInvalidInput;
  }
  largest.bytes *= jobs;  // that many solves at once
  if (jobs > 1) largest.what = "sweep (" + std::to_string(jobs) + " solves at once, -j)";
  if (const int code = CheckMemoryOrReport([&] { return largest; }, o.max_memory,
                                           runs.front().config.memory_limit, o.config_path);
      code != kExitSuccess)
    return code;

  // The table of an earlier sweep goes before the first directory is replaced: whatever
  // happens from here (an interrupt, a failure), no sweep.csv describes directories that have
  // changed since it was written.
  try {
    io::RemoveOutputFile(csv_path, check_csv);
  } catch (const io::OutputRefused& e) {
    spdlog::error("output: {} (checked again before removing the previous table)", e.what());
    return kExitInvalidInput;
  } catch (const std::exception& e) {
    spdlog::error("cannot remove the previous {}: {}", csv_path, e.what());
    return kExitInternalError;
  }
  made.directory.clear();  // from here DIR stays, whatever is in it

  if (o.warm)
    SolveWarm(runs, format, o.quiet);
  else
    SolveInParallel(runs, jobs, format, o.quiet);

  // sweep.csv last, in the order of the values, whatever order they finished in.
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
  // without a finite solution, then one that did not converge (the others are written either
  // way).
  int worst = kExitSuccess;
  for (const int code : {kExitInvalidInput, kExitInternalError, kExitNoSolution, kExitNotConverged})
    if (worst == kExitSuccess && std::any_of(runs.begin(), runs.end(), [&](const ValueRun& r) {
          return r.exit_code == code;
        }))
      worst = code;
  const auto written = std::count_if(
      runs.begin(), runs.end(), [](const ValueRun& r) { return r.outcome == Outcome::kWritten; });
  const auto converged = std::count_if(runs.begin(), runs.end(), [](const ValueRun& r) {
    return r.outcome == Outcome::kWritten && r.status == SolverStatus::kConverged;
  });
  if (worst != kExitSuccess)
    spdlog::warn("wrote {} ({} of {} values written, {} converged)", csv_path, written, runs.size(),
                 converged);
  else if (!o.quiet)
    spdlog::info("wrote {} ({} of {} values solved)", csv_path, written, runs.size());
  return worst;
}

}  // namespace ddpd::commands
