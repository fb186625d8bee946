// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/config/memory_estimate.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>

#include "ddpd/config/config_error.hpp"
#include "ddpd/core/parallel_for.hpp"
#include "ddpd/model/derivative_check.hpp"
#include "ddpd/solver/workspace_size.hpp"

namespace ddpd::io {
namespace {

constexpr double kDouble = 8;
// Per separately allocated buffer: an Eigen matrix's object in its std::vector (24 bytes) and
// its heap block's overhead. The build aligns Eigen's buffers to 64 bytes
// (EIGEN_MAX_ALIGN_BYTES, core/window.hpp), which glibc's malloc does not give, so Eigen asks
// for 64 bytes more and aligns inside the block: 64 + malloc's 8-byte header + rounding to 16
// bytes, 72 to 87 bytes. Measured: a million 2 x 1 matrices in a vector take 120 bytes each
// (16 of data). With 64 here the per-step buffers of small models (the pendulum's 2 x 2 and
// 1 x 2 blocks) were under-counted by 40 bytes each.
constexpr double kMatrixOverhead = 112;
constexpr double kMargin = 1.25;                // for what the terms below do not name
constexpr double kBaseline = 64.0 * (1 << 20);  // the process itself, libraries, small buffers

// The outputs of a solve are streamed into their files (output/text_sink.hpp): a chunk buffer and
// the small JSON parts (summary, iterations, config), never the numbers' text as a whole.
constexpr double kOutputBuffers = 4.0 * (1 << 20);

std::string Join(const std::vector<std::string>& keys) {
  std::string text;
  for (const auto& key : keys) text += (text.empty() ? "" : ", ") + key;
  return text;
}

std::vector<std::string> ModelSizeKeys(const ModelConfig& model, const std::string& prefix) {
  if (model.type == "cstr") return {prefix + "delay", prefix + "dt"};
  if (model.type == "linear") return {prefix + "A"};
  if (model.type == "rnn") return {prefix + "weights"};
  return {};
}

}  // namespace

MemoryEstimate EstimateSolveMemory(const ProblemConfig& config, const Problem& problem) {
  const double n = problem.state_dim(), m = problem.control_dim(), k = problem.num_delays();
  const double N = problem.horizon;
  // Every buffer the solver's constructor allocates, as the solver itself counts them.
  double bytes =
      SolverWorkspace(SolverDimensions::Of(problem), config.solver).Bytes(kMatrixOverhead);
  // Beside the solver: the initial controls as built from the config (m x N, kept through the
  // solve) and the outputs' time column (N + 1 + k numbers, result.json's t and history t).
  bytes += (m * N + N + 1 + k) * kDouble + 2 * kMatrixOverhead;
  bytes += kOutputBuffers;
  // The augmented-Lagrangian outer loop's (N + 1) x C tables (values, multipliers, whether
  // imposed, the multipliers of the previous outer iteration, constraints.csv's text) and its
  // copies of the controls: 6 numbers per step and constraint bound them.
  if (const double C = static_cast<double>(problem.constraints.size()); C > 0)
    bytes += (6 * (N + 1) * C + 2 * m * N) * kDouble + 8 * kMatrixOverhead;
  MemoryEstimate e;
  e.bytes = kBaseline + kMargin * bytes;
  e.what = "solve";
  e.keys = {"horizon"};
  for (const auto& key : ModelSizeKeys(config.model, "model.")) e.keys.push_back(key);
  if (config.model.type == "cstr" || config.model.type == "linear")
    e.keys.push_back("initial_history");
  if (!problem.constraints.empty()) e.keys.push_back("constraints");
  char sizes[160];
  std::snprintf(sizes, sizeof sizes, "n = %.0f, m = %.0f, k = %.0f, N = %.0f", n, m, k, N);
  e.sizes = sizes;
  return e;
}

MemoryEstimate EstimateCheckMemory(const ProblemConfig& config, const Problem& problem) {
  const double n = problem.state_dim(), m = problem.control_dim(), k = problem.num_delays();
  const double N = problem.horizon;
  // The initial controls (as read and in the rollout), the rollout's states and its workspace.
  const double trajectories = (2 * m * N + 2 * n * (N + 1 + k)) * kDouble + 4 * kMatrixOverhead;
  MemoryEstimate e;
  e.bytes = kBaseline + kMargin * (trajectories + DerivativeCheckBytes(problem));
  e.what = "derivative check";
  e.keys = {"horizon"};
  for (const auto& key : ModelSizeKeys(config.model, "model.")) e.keys.push_back(key);
  char sizes[200];
  std::snprintf(sizes, sizeof sizes, "n = %.0f, m = %.0f, k = %.0f, %d active blocks, N = %.0f", n,
                m, k, problem.dynamics->num_active(), N);
  e.sizes = sizes;
  return e;
}

MemoryEstimate EstimateMpcMemory(const ProblemConfig& config, const Problem& model,
                                 const Problem& plant) {
  const RecedingHorizonOptions& c = config.mpc.receding_horizon;
  // One worker's solvers: one of horizon H, or (shrinking) one per distinct horizon length,
  // each costing its share of a solve of H steps.
  std::vector<char> needed(static_cast<size_t>(c.horizon) + 1, 0);
  double steps_sized = 0;
  for (long long i = 0; i < c.steps; i += c.resolve_every) {
    const int h =
        c.shrinking ? static_cast<int>(std::min<long long>(c.horizon, c.steps - i)) : c.horizon;
    if (!needed[h]) needed[h] = 1, steps_sized += h;
  }
  Problem sized = model;
  sized.horizon = c.horizon;
  const MemoryEstimate solve = EstimateSolveMemory(config, sized);
  const double per_worker = (solve.bytes - kBaseline) * steps_sized / c.horizon;
  const double workers = WorkerCount(c.threads, c.samples);
  const double n = plant.state_dim(), m = plant.control_dim(), steps = c.steps;
  // Per sample: its plant states and controls, as doubles and as samples.csv text, and its
  // steps.csv rows.
  // samples.csv and steps.csv are built as text in memory (output/mpc_writer.cpp): up to 25
  // characters per number, and the string's growth doubling it at worst.
  constexpr double kCsvNumber = 2 * 25;
  const double outputs = c.samples * ((steps + 1) * (n + m) * (kDouble + kCsvNumber) +
                                      steps / c.resolve_every * 4 * kCsvNumber);
  MemoryEstimate e;
  e.bytes = kBaseline + per_worker * workers + kMargin * outputs;
  e.what = "mpc run";
  e.keys = {"mpc.horizon", "mpc.steps", "mpc.shrinking", "mpc.samples", "mpc.threads"};
  char sizes[200];
  std::snprintf(sizes, sizeof sizes,
                "n = %d, k = %d, H = %d, %g solver steps per worker, %g workers, %d samples",
                model.state_dim(), model.num_delays(), c.horizon, steps_sized, workers, c.samples);
  e.sizes = sizes;
  return e;
}

MemoryEstimate EstimateSimulateMemory(const ProblemConfig& config, const Problem& plant,
                                      int policy_blocks) {
  const double n = plant.state_dim(), m = plant.control_dim(), k = plant.num_delays();
  const SimulationOptions& run = config.simulation.monte_carlo;
  const double N = plant.horizon, samples = run.samples;
  const double threads = std::max(1, run.threads > 0 ? run.threads : 64);
  double bytes = 0;
  // Every sample's states and controls are kept, then written as samples.csv rows
  // (sample,i,t,x..,u..: up to 25 characters a number, and the string growing) and their
  // statistics.
  bytes += samples * (((N + 1) * n + N * m) * kDouble + 2 * kMatrixOverhead + 64);
  bytes += samples * (N + 1) * (n + m + 3) * 35;
  bytes += 8 * (N + 1) * n * kDouble;  // statistics
  // Per worker: a trajectory and rollout buffers of the plant.
  bytes += threads * (2 * ((N + 1 + k) * n + N * m) * kDouble + 1e5);
  // The policy's gains as read (each number as JSON value and double).
  bytes += N * m * n * std::max(1, policy_blocks) * (16 + 2 * kDouble);
  MemoryEstimate e;
  e.bytes = kBaseline + kMargin * bytes;
  e.what = "simulate";
  e.keys = {"simulation.samples", "horizon"};
  for (const auto& key :
       ModelSizeKeys(config.simulation.has_plant ? config.simulation.plant_model : config.model,
                     config.simulation.has_plant ? "simulation.plant.model." : "model."))
    e.keys.push_back(key);
  char sizes[160];
  std::snprintf(sizes, sizeof sizes, "%.0f samples, n = %.0f, m = %.0f, k = %.0f, N = %.0f",
                samples, n, m, k, N);
  e.sizes = sizes;
  return e;
}

MemoryEstimate EstimateTrainMemory(const TrainConfig& config) {
  const double n = config.network.state_dim, k = config.network.delay_steps,
               m = std::max(1, config.plant.control_dim), v = config.network.visible_dim;
  const double trajectories = config.data.trajectories, steps = config.data.steps;
  const double threads = std::max(1, config.training.threads);
  const double shard = std::min<double>(64, std::max(1, config.training.batch_size));
  const double parameters = (k + 1) * (n * n + n) + n * m + n;
  double bytes = 0;
  // Weights, best weights, gradient, Adam's two moments, a scratch copy, and one gradient per
  // worker thread.
  bytes += (6 + threads) * parameters * kDouble;
  // The data set: pendulum states, inputs and visible observations per step, train and
  // validation copies and the sequences' matrices.
  bytes +=
      trajectories * (steps + 1) * (2 + m + v) * kDouble * 3 + trajectories * 4 * kMatrixOverhead;
  // Back-propagation through time per worker: every step's states, lag pre-activations
  // (k+1 of n) and their adjoints for a shard of sequences; validation rollouts likewise.
  bytes += (threads + 1) * shard * (steps + k + 1) * ((k + 1) * n * 3 + n * 6) * kDouble;
  MemoryEstimate e;
  e.bytes = kBaseline + kMargin * bytes;
  e.what = "train";
  e.keys = {"network.units", "network.delay_steps", "data.trajectories", "data.steps",
            "training.threads"};
  char sizes[200];
  std::snprintf(sizes, sizeof sizes,
                "%.0f units, k = %.0f, %.0f trajectories of %.0f steps, %.0f threads", n, k,
                trajectories, steps, threads);
  e.sizes = sizes;
  return e;
}

double DefaultMemoryBudget() {
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGE_SIZE);
  double total = pages > 0 && page > 0 ? static_cast<double>(pages) * static_cast<double>(page)
                                       : 8.0 * (1ull << 30);
  // A cgroup (container, systemd slice) may allow less than the machine has.
  for (const char* file :
       {"/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory/memory.limit_in_bytes"}) {
    std::ifstream in(file);
    double limit = 0;
    if (in >> limit && limit > 0) total = std::min(total, limit);
  }
  return 0.5 * total;
}

double ParseByteSize(const std::string& text) {
  std::size_t used = 0;
  double value = 0;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    return -1;
  }
  if (!std::isfinite(value) || value <= 0) return -1;
  std::string unit = text.substr(used);
  unit.erase(0, unit.find_first_not_of(' '));
  double scale = 1;
  if (!unit.empty()) {
    const std::string prefixes = "KMGT";
    const std::size_t p =
        prefixes.find(static_cast<char>(std::toupper(static_cast<unsigned char>(unit[0]))));
    if (p == std::string::npos) {
      if (unit != "B") return -1;
    } else {
      scale = std::pow(1024.0, static_cast<double>(p + 1));
      const std::string rest = unit.substr(1);
      if (!rest.empty() && rest != "B" && rest != "iB") return -1;
    }
  }
  return value * scale;
}

std::string FormatBytes(double bytes) {
  const char* units[] = {"B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"};
  int u = 0;
  while (bytes >= 1024 && u < 6) bytes /= 1024, ++u;
  char text[64];
  // Three significant digits, but 1000 to 1023 in full (%.3g would print 1e+03).
  std::snprintf(text, sizeof text, u == 0 || bytes >= 999.5 ? "%.0f %s" : "%.3g %s", bytes,
                units[u]);
  return text;
}

void CheckMemoryBudget(const MemoryEstimate& estimate, const std::string& flag, double config_limit,
                       const std::string& source) {
  double budget = DefaultMemoryBudget();
  std::string from =
      "the default, half of this machine's memory; raise it with --max-memory or limits.memory";
  if (!flag.empty()) {
    budget = ParseByteSize(flag);
    if (budget <= 0)
      throw ConfigError(
          {{"--max-memory " + flag, "", "expected a size such as 8G, 512M or 1000000 (bytes)"}});
    from = "--max-memory";
  } else if (config_limit > 0) {
    budget = config_limit;
    from = "limits.memory";
  }
  if (estimate.bytes <= budget) return;
  throw ConfigError({{source, "",
                      "this " + estimate.what + " would need about " + FormatBytes(estimate.bytes) +
                          " of memory (" + estimate.sizes + "; driven by " + Join(estimate.keys) +
                          "), more than the limit of " + FormatBytes(budget) + " (" + from +
                          "); nothing was allocated"}});
}

}  // namespace ddpd::io
