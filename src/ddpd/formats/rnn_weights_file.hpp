// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The weights file of a delayed recurrent network (models/rnn_weights.hpp, paper eq:nn), as
// written by `ddpd train` and read by `model: {type: rnn, weights: PATH}`.
//
// Format (JSON, one object; every key below is required unless marked optional, and no other
// top-level key is allowed, so that a typo is an error, not a silently ignored field):
//
//   {
//     "format": "ddpd-delayed-rnn",        // exactly this string
//     "version": 1,                        // integer; only 1 exists
//     "delay_steps": k,                    // integer >= 0: the network has k+1 lag blocks
//     "state_dim": n,                      // integer >= 1: visible + hidden units
//     "visible_dim": v,                    // integer 1..n: x[0..v-1] are the visible states
//     "control_dim": m,                    // integer >= 1
//     "activation": "tanh",                // the only activation
//     "dt": 0.02,                          // optional: seconds per network step (> 0)
//     "lag_weights": [W_0, ..., W_k],      // k+1 matrices, each n rows of n numbers
//     "lag_biases": [b_0, ..., b_k],       // k+1 lists of n numbers
//     "input_weight": W_u,                 // n rows of m numbers
//     "input_bias": b_u,                   // n numbers
//     "observation": {                     // what the visible states mean
//       "kind": "pendulum",                // "pendulum": v = scale (sin theta, -cos theta),
//       "scale": 0.9,                      //   needs visible_dim = 2 and scale > 0;
//       "plant": {"type": ..., ...},       // "cartpole_positions": the cart-pole's positions
//       ...                                //   (visible_dim = 3); "expressions": the list
//     },                                   //   "expressions" (visible_dim strings) of the
//                                          //   plant's states; "state": the whole state;
//                                          //   "none": no observation map (no at-rest window).
//                                          // "plant" (the resolved model section the data came
//                                          // from, config/observation_config.hpp) is required for
//                                          // every kind but pendulum and none; other keys are
//                                          // free-form and kept as they are
//     "training": {...}                    // free-form record (config, epochs, loss,
//   }                                      //   validation_rmse, seconds, seed, ...)
//
// Every number must be finite (JSON has no NaN or infinity; a value that overflows a double,
// such as 1e999, or a null is rejected). Matrices are lists of rows. Doubles are written with
// 17 significant digits, so a save/load round trip is bit-exact.

#include <nlohmann/json.hpp>
#include <string>

#include "ddpd/models/rnn_weights.hpp"
#include "ddpd/output/output_directory.hpp"

namespace ddpd::io {

inline constexpr const char* kRnnWeightsFormat = "ddpd-delayed-rnn";
inline constexpr int kRnnWeightsVersion = 1;

struct RnnWeightsFile {
  RnnWeights weights;
  std::string observation_kind =
      "pendulum";                  // pendulum | cartpole_positions | expressions | state | none
  double observation_scale = 0.9;  // pendulum: v = scale (sin theta, -cos theta)
  double dt = 0;                   // seconds per step; 0: not recorded in the file
  // The other keys of "observation" ("plant": the model section the data came from; the
  // expressions).
  nlohmann::json observation_extra = nlohmann::json::object();
  nlohmann::json training = nlohmann::json::object();  // free-form
};

// Reads and checks the whole file. Throws ConfigError (config/config_error.hpp) with one issue
// whose location is the path, whose key is the JSON key at fault (e.g. "lag_weights[2][5]") and
// whose message says what was expected and found. Never crashes on a malformed file.
RnnWeightsFile LoadRnnWeightsFile(const std::string& path);
// The same checks on the file's text; source names it in the issues (as path does above).
RnnWeightsFile ParseRnnWeightsText(const std::string& text, const std::string& source);

// A weights file records its plant (observation.plant), which the model registry reads back;
// that plant may itself be an rnn model naming a weights file, and so on. While a weights file
// (and so its recorded plant) is being read, a WeightsFileNesting for it lives on the stack:
// entering a file already being read on this thread (a file that names itself, A -> B -> A) or
// nesting more than kMaxWeightsFileNesting files is refused instead of recursing until the
// stack overflows. Files are the same when they are the same inode (./w.json and a link to it).
inline constexpr int kMaxWeightsFileNesting = 16;
class WeightsFileNesting {
 public:
  explicit WeightsFileNesting(const std::string& path);
  ~WeightsFileNesting();
  WeightsFileNesting(const WeightsFileNesting&) = delete;
  WeightsFileNesting& operator=(const WeightsFileNesting&) = delete;
  // "" when path was entered; else why not, naming the chain of files ("A -> B -> A").
  const std::string& error() const { return error_; }

 private:
  bool entered_ = false;
  std::string error_;
};

// The JSON document of `file` (checked first: throws std::invalid_argument when the weights
// are not valid, the observation is inconsistent, or dt is negative or not finite).
nlohmann::json RnnWeightsToJson(const RnnWeightsFile& file);

// "" if path may receive a weights file, else why not: an existing file is replaced only if it
// is a ddpd weights file (judged from its first kOutputPrefixBytes: a 300 MB JSON is not
// parsed to decide), never a directory, FIFO or device, nor one of inputs.
std::string CheckWeightsOutputPath(const std::string& path,
                                   const std::vector<InputFile>& inputs = {});

// Writes RnnWeightsToJson(file) to path atomically: to a temporary file beside it, then renamed
// over path, so a reader never sees a half-written file. Throws std::invalid_argument (bad
// contents), OutputRefused (path stopped being replaceable: CheckWeightsOutputPath is checked
// again under the directory's lock right before the rename) or std::runtime_error (I/O),
// leaving any previous file at path untouched.
void SaveRnnWeightsFile(const std::string& path, const RnnWeightsFile& file);

}  // namespace ddpd::io
