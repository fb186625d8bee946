// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Memory a run will need, estimated from the config's sizes before anything large is
// allocated, and the budget it must fit (docs/outputs.md, "Resource limits"). The estimates are
// deliberately conservative (every buffer the solver, the simulation or the trainer keeps,
// the outputs' buffers (they are streamed), and allocation overhead, with margins); a run whose
// estimate exceeds the budget is refused with exit code 2, naming the keys that drive it.

#include <cstdint>
#include <string>
#include <vector>

#include "ddpd/config/problem_config.hpp"
#include "ddpd/config/train_config.hpp"
#include "ddpd/model/problem.hpp"

namespace ddpd::io {

struct MemoryEstimate {
  double bytes = 0;
  std::string what;               // "solve", "simulate", "train"
  std::vector<std::string> keys;  // the config keys that drive it, e.g. "horizon", "model.delay"
  std::string sizes;              // e.g. "n = 4, m = 2, k = 10, N = 100"
};

MemoryEstimate EstimateSolveMemory(const ProblemConfig& config, const Problem& problem);
// ddpd check: the rollout of the initial controls and the derivative check's dense matrices
// (model/derivative_check.hpp).
MemoryEstimate EstimateCheckMemory(const ProblemConfig& config, const Problem& problem);
MemoryEstimate EstimateSimulateMemory(const ProblemConfig& config, const Problem& plant,
                                      int policy_blocks);
// ddpd mpc: every worker's solvers (one per horizon length when shrinking) and the outputs.
MemoryEstimate EstimateMpcMemory(const ProblemConfig& config, const Problem& model,
                                 const Problem& plant);
MemoryEstimate EstimateTrainMemory(const TrainConfig& config);

// The default budget: half of the machine's physical memory (or of the cgroup's limit when
// that is smaller).
double DefaultMemoryBudget();

// "8G", "512M", "1.5GiB", "1000000" (bytes): the number of bytes, or -1 if text is not a size.
// Suffixes K, M, G, T are powers of 1024 (with or without "iB" / "B").
double ParseByteSize(const std::string& text);

// "1.5 GiB" and the like, for messages.
std::string FormatBytes(double bytes);

// Throws ConfigError when estimate exceeds the budget: flag (--max-memory, "" if not given)
// over config_limit (limits.memory, 0 if not given) over DefaultMemoryBudget(). A flag that is
// not a size is a ConfigError too.
void CheckMemoryBudget(const MemoryEstimate& estimate, const std::string& flag, double config_limit,
                       const std::string& source);

}  // namespace ddpd::io
