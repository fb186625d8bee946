// libFuzzer target: the training config of `ddpd train` from YAML text (with the same leading
// "#set KEY.PATH=VALUE" override lines as fuzz_config) to the checked options the trainer is
// given (apps/ddpd/train_command.cpp). Generating the data set and training are not run: they
// are the work the config asks for, not input handling.

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "ddpd/io/train_config.hpp"
#include "ddpd/train/rnn_trainer.hpp"
#include "fuzz_common.hpp"

using namespace ddpd;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::vector<io::Override> overrides;
  for (size_t at = 0; text.compare(at, 5, "#set ") == 0;) {
    const size_t end = text.find('\n', at);
    const std::string option = text.substr(at + 5, end == std::string::npos ? std::string::npos : end - at - 5);
    if (!fuzz::CleanErrorOr([&] { overrides.push_back(io::ParseOverride(option)); })) return 0;
    if (end == std::string::npos) break;
    at = end + 1;
  }
  io::TrainConfig config;
  if (!fuzz::CleanErrorOr([&] { config = io::ParseTrainConfig(text, "fuzz.yaml", overrides); })) return 0;
  // A validated config must pass the trainer's and the data generator's own checks, which
  // throw std::invalid_argument (exit 2 only for the data set; TrainRnn's would be exit 1).
  fuzz::Check(config.training.Validate().empty(),
              "training options of a validated config are invalid: " + config.training.Validate());
  fuzz::Check(config.data.Validate().empty(),
              "data options of a validated config are invalid: " + config.data.Validate());
  fuzz::Check(!config.weights_path.empty(), "no weights path resolved");
  (void)io::ToJson(config).dump();
  // The initial network has (k+1) n^2 + ... weights; k <= 1000 and n <= 4096 are valid, so this
  // can be gigabytes by config. Build it only when small (the sizes the shipped configs use).
  const double weights = (config.network.delay_steps + 1.0) * config.network.units * config.network.units;
  if (weights <= 1e6) {
    train::InitOptions init;
    init.delay_steps = config.network.delay_steps;
    init.state_dim = config.network.units;
    init.visible_dim = config.network.visible;
    init.control_dim = 1;
    init.gain = config.network.init_gain;
    init.input_scale = config.data.input_bound > 0 ? config.data.input_bound : 1.0;
    init.seed = config.training.seed;
    // `ddpd train` reports std::invalid_argument from here as a bad config (exit 2): clean too.
    try {
      const RnnWeights w = train::InitialWeights(init, train::PendulumRestVisible(config.pendulum));
      fuzz::Check(w.Validate().empty(), "initial weights of a validated config are invalid: " + w.Validate());
    } catch (const std::invalid_argument&) {
    }
  }
  return 0;
}
