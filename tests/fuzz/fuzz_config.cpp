// libFuzzer target: a problem config from YAML text to a validated Problem, as `ddpd solve`
// and `ddpd simulate` get there (apps/ddpd/config_loading.hpp, solve_command.cpp,
// simulate_command.cpp): --set overrides -> ParseProblemConfig -> BuildProblem / BuildPlant ->
// BuildInitialControls, plus the resolved-config JSON of `-v`.
//
// Input: YAML text. Leading lines "#set KEY.PATH=VALUE" are also passed as --set overrides
// (they are YAML comments, so the document itself is unchanged and configs/*.yaml are valid
// seeds as they are). Run from the repository root: the shipped configs name
// data/pendulum_rnn.json relative to it.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "ddpd/io/problem_builder.hpp"
#include "ddpd/io/problem_config.hpp"
#include "fuzz_common.hpp"

namespace {

using namespace ddpd;

// Overrides from the leading "#set " lines; a malformed one is a clean error (exit 2 in the
// CLI), reported by ParseOverride, after which the input is done.
bool LeadingOverrides(const std::string& text, std::vector<io::Override>& out) {
  size_t at = 0;
  while (text.compare(at, 5, "#set ") == 0) {
    const size_t end = text.find('\n', at);
    const std::string option = text.substr(at + 5, end == std::string::npos ? std::string::npos : end - at - 5);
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
  fuzz::Check(problem.state_dim() == model.state_dim && problem.control_dim() == model.control_dim &&
                  problem.num_delays() == model.delay_steps,
              std::string(what) + " sizes differ from the config's model");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::vector<io::Override> overrides;
  if (!LeadingOverrides(text, overrides)) return 0;

  io::ProblemConfig config;
  if (!fuzz::CleanErrorOr([&] { config = io::ParseProblemConfig(text, "fuzz.yaml", overrides); })) return 0;

  fuzz::Check(config.solver.Validate().empty(),
              "solver options of a validated config are invalid: " + config.solver.Validate());
  const Problem problem = io::BuildProblem(config);  // any exception here is a finding (uncaught)
  CheckProblem(problem, config.model, "the problem");
  (void)io::ToJson(config).dump();  // `ddpd solve -v` prints it

  // `ddpd simulate`: the plant may be rejected (a quadratic cost of other sizes), cleanly.
  fuzz::CleanErrorOr([&] {
    const Problem plant = io::BuildPlant(config);
    CheckProblem(plant, config.simulation.has_plant ? config.simulation.plant_model : config.model, "the plant");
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
  return 0;
}
