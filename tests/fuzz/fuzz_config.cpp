// SPDX-License-Identifier: BSD-3-Clause
// libFuzzer target for both YAML config readers (they share config_document and yaml_reader,
// so one target and one corpus serve both; every input goes through each):
// - a problem config from YAML text to a validated Problem, as `ddpd solve` and `ddpd simulate`
//   get there (src/ddpd/commands/config_loading.hpp, solve_command.cpp, simulate_command.cpp):
//   --set overrides -> ParseProblemConfig -> BuildProblem / BuildPlant / BuildMpcPlant ->
//   BuildInitialControls, plus the resolved-config JSON of `-v`;
// - a training config to the checked options `ddpd train` gives the trainer
//   (src/ddpd/commands/train_command.cpp). Generating the data set and training are not run: they
//   are the work the config asks for, not input handling.
//
// Input: YAML text. Leading lines "#set KEY.PATH=VALUE" are also passed as --set overrides
// (they are YAML comments, so the document itself is unchanged and configs/*.yaml are valid
// seeds as they are). Run from the repository root: the shipped configs name
// data/pendulum_rnn.json relative to it.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "ddpd/config/problem_config.hpp"
#include "ddpd/config/registry/problem_builder.hpp"
#include "ddpd/config/train_config.hpp"
#include "ddpd/train/rnn_trainer.hpp"
#include "fuzz_common.hpp"

namespace {

using namespace ddpd;

// Overrides from the leading "#set " lines; a malformed one is a clean error (exit 2 in the
// CLI), reported by ParseOverride, after which the input is done.
bool LeadingOverrides(const std::string& text, std::vector<io::Override>& out) {
  size_t at = 0;
  while (text.compare(at, 5, "#set ") == 0) {
    const size_t end = text.find('\n', at);
    const std::string option =
        text.substr(at + 5, end == std::string::npos ? std::string::npos : end - at - 5);
    if (!fuzz::CleanErrorOr([&] { out.push_back(io::ParseOverride(option)); })) return false;
    if (end == std::string::npos) break;
    at = end + 1;
  }
  return true;
}

// A validated config must give a problem the solver accepts: Solver's constructor throws
// std::invalid_argument otherwise, which `ddpd solve` would report as an internal error.
void CheckProblem(const Problem& problem, const io::ModelConfig& model, const char* what) {
  const std::string why = problem.Validate();
  fuzz::Check(why.empty(), std::string(what) + " of a validated config is invalid: " + why);
  // The model's own states: a model with dead time carries past controls after them.
  fuzz::Check(problem.dynamics->model_state_dim() == model.state_dim &&
                  problem.control_dim() == model.control_dim &&
                  problem.num_delays() == model.delay_steps,
              std::string(what) + " sizes differ from the config's model");
}

// The constraints of a validated config are what the solver's outer loop relies on
// (model/path_constraint.hpp): the functions their steps need, a sign of +1 or -1, blocks in the
// window, a positive finite weight exactly when soft, and no control at the terminal step.
void CheckConstraints(const Problem& problem) {
  for (const Constraint& c : problem.constraints) {
    const std::string what = "constraint '" + c.name + "' of a validated config: ";
    fuzz::Check(!c.name.empty(), what + "no name");
    fuzz::Check(c.sign == 1.0 || c.sign == -1.0, what + "a sign other than +1 or -1");
    const bool needs_stage = c.steps != ConstraintSteps::kTerminal;
    const bool needs_terminal = c.steps != ConstraintSteps::kControls;
    fuzz::Check(!needs_stage || c.stage, what + "no stage function");
    fuzz::Check(!needs_terminal || c.terminal, what + "no terminal function");
    fuzz::Check(!(c.steps == ConstraintSteps::kTerminal && c.reads_controls),
                what + "a terminal constraint reads a control");
    fuzz::Check(!(c.steps == ConstraintSteps::kStates && c.reads_controls),
                what + "a state constraint reads a control");
    fuzz::Check(std::is_sorted(c.blocks.begin(), c.blocks.end()) &&
                    std::adjacent_find(c.blocks.begin(), c.blocks.end()) == c.blocks.end(),
                what + "blocks not sorted and unique");
    for (int j : c.blocks)
      fuzz::Check(0 <= j && j <= problem.num_delays(), what + "a block outside the window");
    fuzz::Check(c.hard() == (c.soft_weight == 0) &&
                    (c.hard() || (c.soft_weight > 0 && std::isfinite(c.soft_weight))),
                what + "a soft weight that is not > 0 and finite (or one on a hard constraint)");
  }
}

void ProblemConfigPath(const std::string& text, const std::vector<io::Override>& overrides) {
  io::ProblemConfig config;
  if (!fuzz::CleanErrorOr([&] { config = io::ParseProblemConfig(text, "fuzz.yaml", overrides); }))
    return;

  fuzz::Check(config.solver.Validate().empty(),
              "solver options of a validated config are invalid: " + config.solver.Validate());
  const Problem problem = io::BuildProblem(config);  // any exception here is a finding (uncaught)
  CheckProblem(problem, config.model, "the problem");
  CheckConstraints(problem);
  (void)io::ToJson(config).dump();  // `ddpd solve -v` prints it

  // `ddpd simulate`: the plant may be rejected (a quadratic cost of other sizes), cleanly.
  fuzz::CleanErrorOr([&] {
    const Problem plant = io::BuildPlant(config);
    CheckProblem(plant, config.simulation.has_plant ? config.simulation.plant_model : config.model,
                 "the plant");
  });
  // `ddpd mpc`: its plant the same way.
  if (config.mpc.present)
    fuzz::CleanErrorOr([&] {
      const Problem plant = io::BuildMpcPlant(config);
      CheckProblem(plant, config.mpc.has_plant ? config.mpc.plant_model : config.model,
                   "the mpc plant");
    });

  // The initial controls are m x N doubles. horizon may legitimately be up to 10^7 and m is
  // whatever the model says, so a valid config can ask for gigabytes here; that is the user's
  // request, not a defect, and would only trip -malloc_limit_mb. Skip beyond 2^22 entries (32 MiB).
  // A controls file is only read when it is a regular file: a fuzzed path may name a device
  // (/dev/zero, /dev/stdin) that the CLI would read on the user's word but that would only hang
  // the fuzzer. The CSV reader itself has its own target (fuzz_controls_csv).
  const double entries = static_cast<double>(config.model.control_dim) * config.horizon;
  std::error_code ignored;
  const bool file_ok = config.initial_controls.kind != io::InitialControlsConfig::Kind::kFile ||
                       std::filesystem::is_regular_file(config.initial_controls.file, ignored);
  if (entries <= (1 << 22) && file_ok) {
    fuzz::CleanErrorOr([&] {
      const Matrix u = io::BuildInitialControls(config);
      fuzz::Check(u.rows() == config.model.control_dim && u.cols() == config.horizon,
                  "initial controls are not m x N");
      fuzz::Check(u.allFinite(), "initial controls are not finite");
    });
  }
}

void TrainConfigPath(const std::string& text, const std::vector<io::Override>& overrides) {
  io::TrainConfig config;
  if (!fuzz::CleanErrorOr([&] { config = io::ParseTrainConfig(text, "fuzz.yaml", overrides); }))
    return;
  // A validated config must pass the trainer's and the data generator's own checks, which
  // throw std::invalid_argument (exit 2 only for the data set; TrainRnn's would be exit 1).
  fuzz::Check(config.training.Validate().empty(),
              "training options of a validated config are invalid: " + config.training.Validate());
  fuzz::Check(config.data.Validate().empty(),
              "data options of a validated config are invalid: " + config.data.Validate());
  fuzz::Check(config.excitation.Validate(config.plant.control_dim).empty(),
              "excitation options of a validated config are invalid: " +
                  config.excitation.Validate(config.plant.control_dim));
  fuzz::Check(!config.weights_path.empty(), "no weights path resolved");
  (void)io::ToJson(config).dump();
  // The initial network has (k+1) n^2 + ... weights; k <= 1000 and n <= 4096 are valid, so this
  // can be gigabytes by config. Build it only when small (the sizes the shipped configs use).
  const double weights =
      (config.network.delay_steps + 1.0) * config.network.state_dim * config.network.state_dim;
  if (weights <= 1e6) {
    // `ddpd train` reports std::invalid_argument from here as a bad config (exit 2): clean too.
    try {
      const io::TrainingPlant plant = io::BuildTrainingPlant(config);
      const train::InitOptions init = io::InitialNetworkOptions(config, plant);
      const RnnWeights w = train::InitialWeights(init, plant.observation->RestValue());
      fuzz::Check(w.Validate().empty(),
                  "initial weights of a validated config are invalid: " + w.Validate());
    } catch (const std::invalid_argument&) {
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::vector<io::Override> overrides;
  if (!LeadingOverrides(text, overrides)) return 0;
  ProblemConfigPath(text, overrides);
  TrainConfigPath(text, overrides);
  return 0;
}
