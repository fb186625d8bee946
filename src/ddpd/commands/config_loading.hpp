#pragma once
// Shared by the subcommands: read a config with its --set overrides, and report its errors.

#include <spdlog/spdlog.h>

#include <string>
#include <vector>

#include "ddpd/io/problem_config.hpp"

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

}  // namespace ddpd::commands
