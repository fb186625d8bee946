// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Shared by the subcommands: read a config with its --set overrides, and report its errors.

#include <spdlog/spdlog.h>

#include <string>
#include <vector>

#include "ddpd/commands/exit_codes.hpp"
#include "ddpd/commands/interrupt_notice.hpp"
#include "ddpd/config/memory_estimate.hpp"
#include "ddpd/config/problem_config.hpp"
#include "ddpd/config/registry/problem_builder.hpp"
#include "ddpd/output/output_directory.hpp"

namespace ddpd::commands {

inline io::ProblemConfig LoadConfigOrThrow(const std::string& path,
                                           const std::vector<std::string>& override_texts) {
  std::vector<io::Override> overrides;
  for (const auto& text : override_texts) overrides.push_back(io::ParseOverride(text));
  return io::LoadProblemConfig(path, overrides);
}

inline void ReportConfigError(const io::ConfigError& error, const std::string& config_path) {
  for (const auto& issue : error.issues()) spdlog::error("{}", issue.ToString());
  spdlog::error("{}: {} problem{} found; nothing was written", config_path, error.issues().size(),
                error.issues().size() == 1 ? "" : "s");
}

// The config and its initial controls, or the exit code after reporting why not.
struct LoadedProblemConfig {
  io::ProblemConfig config;
  Matrix initial_controls;
  int exit_code = 0;  // kExitSuccess, or kExitInvalidInput when reported
};
inline LoadedProblemConfig LoadConfigAndControls(const std::string& path,
                                                 const std::vector<std::string>& overrides) {
  LoadedProblemConfig loaded;
  try {
    loaded.config = LoadConfigOrThrow(path, overrides);
    loaded.initial_controls = io::BuildInitialControls(loaded.config);
  } catch (const io::ConfigError& e) {
    ReportConfigError(e, path);
    loaded.exit_code = kExitInvalidInput;
  }
  return loaded;
}

// Checks estimate() (an config/memory_estimate.hpp estimate) against --max-memory, limits.memory or
// the default budget; 0 when within it, else kExitInvalidInput after reporting why.
template <class Estimate>
int CheckMemoryOrReport(Estimate&& estimate, const std::string& max_memory, double memory_limit,
                        const std::string& config_path) {
  try {
    io::CheckMemoryBudget(estimate(), max_memory, memory_limit, config_path);
  } catch (const io::ConfigError& e) {
    ReportConfigError(e, config_path);
    return kExitInvalidInput;
  }
  return kExitSuccess;
}

// The same for a solve of problem (ddpd solve, ddpd bench).
inline int CheckSolveMemoryOrReport(const io::ProblemConfig& config, const Problem& problem,
                                    const std::string& max_memory, const std::string& config_path) {
  return CheckMemoryOrReport([&] { return io::EstimateSolveMemory(config, problem); }, max_memory,
                             config.memory_limit, config_path);
}

// 0 when directory may receive the results (and spares inputs), else kExitInvalidInput after
// reporting why not.
inline int CheckOutputDirectoryOrReport(const std::string& directory,
                                        const std::vector<io::InputFile>& inputs) {
  if (const std::string why = io::CheckOutputDirectory(directory, inputs); !why.empty()) {
    spdlog::error("output: {}", why);
    return kExitInvalidInput;
  }
  return kExitSuccess;
}

// Runs write() (a staged writer of io/output_directory) with the interrupt notice for `what`,
// reporting a warning, a refusal (exit 2) or a failure (exit 1); 0 when written.
template <class Write>
int WriteAndReport(const std::string& what, Write&& write) {
  try {
    OutputNotice notice(what + "/");
    const io::WriteReport report = write();
    notice.Written();
    if (!report.warning.empty()) spdlog::warn("{}", report.warning);
  } catch (const io::OutputRefused& e) {
    spdlog::error("output: {}", e.what());
    return kExitInvalidInput;
  } catch (const std::exception& e) {
    spdlog::error("writing {}: {}", what, e.what());
    return kExitInternalError;
  }
  return kExitSuccess;
}

}  // namespace ddpd::commands
