// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/config/load_problem.hpp"

#include "ddpd/config/problem_config.hpp"
#include "ddpd/config/registry/problem_builder.hpp"

namespace ddpd {

LoadedProblem LoadProblem(const std::string& path, const std::vector<std::string>& override_texts) {
  std::vector<io::Override> overrides;
  overrides.reserve(override_texts.size());
  for (const auto& text : override_texts) overrides.push_back(io::ParseOverride(text));
  const io::ProblemConfig config = io::LoadProblemConfig(path, overrides);
  LoadedProblem loaded;
  loaded.initial_controls = io::BuildInitialControls(config);
  loaded.problem = io::BuildProblem(config);
  loaded.solver_options = config.solver;
  loaded.resolved_config = io::ToJson(config).dump();
  return loaded;
}

}  // namespace ddpd
