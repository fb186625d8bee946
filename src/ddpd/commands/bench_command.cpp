// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/commands/bench_command.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "ddpd/commands/config_loading.hpp"
#include "ddpd/commands/exit_codes.hpp"
#include "ddpd/config/memory_estimate.hpp"
#include "ddpd/config/registry/problem_builder.hpp"
#include "ddpd/formats/csv_field.hpp"
#include "ddpd/formats/number_format.hpp"
#include "ddpd/output/output_file.hpp"
#include "ddpd/solver/solver.hpp"

namespace ddpd::commands {
namespace fs = std::filesystem;
namespace {

// One timed solve, reduced to the numbers the table shows.
struct Run {
  int iterations = 0, backward_passes = 0;
  double setup_s = 0, solve_s = 0, derivatives_s = 0, backward_s = 0, line_search_s = 0;
  double final_cost = 0;
  double per_iteration_s() const { return iterations ? solve_s / iterations : 0; }
  double per_backward_pass_s() const { return backward_passes ? backward_s / backward_passes : 0; }
};

double Median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  const size_t n = values.size();
  return n == 0 ? 0 : (n % 2 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]));
}

}  // namespace

int RunBench(const BenchCommandOptions& o) {
  const LoadedProblemConfig loaded = LoadConfigAndControls(o.config_path, o.overrides);
  if (loaded.exit_code != kExitSuccess) return loaded.exit_code;
  const io::ProblemConfig& config = loaded.config;
  const Matrix& initial_controls = loaded.initial_controls;
  // The CSV replaces only an earlier bench CSV, never an input (the config) or a user's file.
  const auto is_bench_csv = [](const std::string& prefix) {
    return prefix.rfind("run,n,m,k,N,method,backend,", 0) == 0;
  };
  const auto check_csv = [&] {
    return io::CheckOutputFile(o.csv_path, is_bench_csv, "a ddpd bench CSV",
                               io::InputFiles(config));
  };
  if (!o.csv_path.empty()) {
    std::string why;
    try {
      why = check_csv();
    } catch (const io::OutputIoError& e) {
      spdlog::error("--csv: {}", e.what());
      return kExitInternalError;
    }
    // The CSV is written beside its path and renamed over it; a missing directory would fail
    // that only after the whole benchmark.
    if (const fs::path parent = io::ResolveOutputPath(o.csv_path).parent_path();
        why.empty() && !fs::is_directory(parent))
      why = o.csv_path + ": the directory " + parent.string() +
            " does not exist; expected an existing directory "
            "(bench does not create one)";
    if (!why.empty()) {
      spdlog::error("--csv: {}", why);
      return kExitInvalidInput;
    }
  }
  const Problem problem = io::BuildProblem(config);
  if (const int code = CheckSolveMemoryOrReport(config, problem, o.max_memory, o.config_path);
      code != kExitSuccess)
    return code;
  std::vector<Run> runs;
  for (int r = 0; r < o.repeat; ++r) {
    const auto start = std::chrono::steady_clock::now();
    Solver solver(problem, config.solver);  // workspace sizing is set-up, timed apart
    Run run;
    run.setup_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const SolveSummary summary = solver.Solve(initial_controls);
    if (summary.status == SolverStatus::kNoFiniteSolution) {
      spdlog::error("{}", summary.Message());
      return kExitNoSolution;
    }
    run.iterations = summary.iterations;
    run.solve_s = summary.solve_time_s;
    run.final_cost = summary.final_cost;
    for (const auto& record : summary.history) {
      run.backward_passes += record.backward_passes;
      run.derivatives_s += record.derivatives_s;
      run.backward_s += record.backward_s;
      run.line_search_s += record.line_search_s;
    }
    runs.push_back(run);
  }
  auto median = [&](auto field) {
    std::vector<double> values;
    for (const Run& run : runs) values.push_back(field(run));
    return Median(values);
  };
  const Run& first = runs.front();
  std::printf("bench %s: n = %d, m = %d, k = %d, N = %d, method %s, backend %s; %d solves\n",
              o.config_path.c_str(), problem.state_dim(), problem.control_dim(),
              problem.num_delays(), problem.horizon, ToString(config.solver.method),
              ToString(config.solver.backend), o.repeat);
  std::printf("  iterations %d, backward passes %d, final cost %.15g\n", first.iterations,
              first.backward_passes, first.final_cost);
  std::printf("  %-28s %12s\n", "median of", "ms");
  const std::pair<const char*, double> rows[] = {
      {"set-up (workspace)", median([](const Run& r) { return r.setup_s; })},
      {"solve", median([](const Run& r) { return r.solve_s; })},
      {"  derivatives (total)", median([](const Run& r) { return r.derivatives_s; })},
      {"  backward passes (total)", median([](const Run& r) { return r.backward_s; })},
      {"  line search (total)", median([](const Run& r) { return r.line_search_s; })},
      {"per iteration", median([](const Run& r) { return r.per_iteration_s(); })},
      {"per backward pass", median([](const Run& r) { return r.per_backward_pass_s(); })},
  };
  for (const auto& [name, seconds] : rows) std::printf("  %-28s %12.4f\n", name, 1e3 * seconds);

  if (!o.csv_path.empty()) {
    std::string csv =
        "run,n,m,k,N,method,backend,iterations,backward_passes,setup_s,solve_s,derivatives_s,"
        "backward_s,line_search_s,per_iteration_s,per_backward_pass_s\n";
    auto row = [&](const std::string& name, const Run& run) {
      csv += io::CsvField(name) + "," + std::to_string(problem.state_dim()) + "," +
             std::to_string(problem.control_dim()) + "," + std::to_string(problem.num_delays()) +
             "," + std::to_string(problem.horizon) + "," +
             io::CsvField(ToString(config.solver.method)) + "," +
             io::CsvField(ToString(config.solver.backend)) + "," + std::to_string(run.iterations) +
             "," + std::to_string(run.backward_passes);
      for (double v : {run.setup_s, run.solve_s, run.derivatives_s, run.backward_s,
                       run.line_search_s, run.per_iteration_s(), run.per_backward_pass_s()})
        csv += ",", io::AppendNumber(csv, v);
      csv += "\n";
    };
    for (size_t r = 0; r < runs.size(); ++r) row(std::to_string(r + 1), runs[r]);
    Run med = first;
    med.setup_s = rows[0].second, med.solve_s = rows[1].second, med.derivatives_s = rows[2].second;
    med.backward_s = rows[3].second, med.line_search_s = rows[4].second;
    row("median", med);
    try {
      io::WriteFileAtomically(o.csv_path, csv, check_csv);  // a full disk leaves the old file whole
    } catch (const io::OutputRefused& e) {
      spdlog::error("--csv: {} (checked again before replacing); nothing was written", e.what());
      return kExitInvalidInput;
    } catch (const std::exception& e) {
      spdlog::error("cannot write {}: {}", o.csv_path, e.what());
      return kExitInternalError;
    }
  }
  return kExitSuccess;
}

}  // namespace ddpd::commands
