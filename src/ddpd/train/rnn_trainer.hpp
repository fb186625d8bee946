// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Training of the delayed recurrent network of the paper (eq:nn) by back-propagation through
// time over whole sequences, with Adam and mini-batches:
//
//   x_{i+1} = tanh(W_u u_i + b_u + sum_{j=0}^{k} tanh(W_j x_{i-j} + b_j)),   x = [visible; hidden]
//
// Every sequence starts from the same window: [visible rest; hidden = 0] repeated k+1 times (the
// convention shared with the swing-up). The network then runs open loop on the recorded inputs
// (it never sees the data inside a sequence), and the loss is the mean squared error of the
// visible states over all steps; the hidden units are free. So the training loss is the
// multi-step prediction error itself, and the validation RMSE is its square root on held-out
// sequences.
//
// Batched: a mini-batch is processed as n x B matrices per time step. The k+1 lag blocks are
// stacked, so one time step costs three GEMMs of size (k+1)n x n x B (one forward, two
// backward). A batch is cut into shards of at most kShardColumns sequences whose gradients are
// summed in shard order; threads only decide who computes which shard, so the result is bit for
// bit the same for any number of threads. No I/O here.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "ddpd/core/random_bits.hpp"
#include "ddpd/core/window.hpp"
#include "ddpd/models/rnn_weights.hpp"

namespace ddpd::train {

// Portable seeded uniform numbers (RandomBits, 53-bit mantissas): the same (seed, stream) gives
// the same numbers everywhere.
class UniformStream {
 public:
  UniformStream(uint64_t seed, uint64_t stream);
  double Next();  // in [0, 1)
  double Next(double lo, double hi) { return lo + (hi - lo) * Next(); }
  uint64_t Below(uint64_t count);  // in 0..count-1 (count >= 1)

 private:
  RandomBits bits_;
};

// Sequences with one shared initial window. inputs[i] is m x S (u_i of every sequence), targets[i]
// is v x S (the visible state x_{i+1} to predict), i = 0..steps-1.
struct SequenceDataset {
  Vector initial_visible;       // v: the visible part of every block of the initial window
  std::vector<Matrix> inputs;   // steps entries, m x S
  std::vector<Matrix> targets;  // steps entries, v x S
  int steps() const { return static_cast<int>(inputs.size()); }
  int size() const { return inputs.empty() ? 0 : static_cast<int>(inputs[0].cols()); }
  int control_dim() const { return inputs.empty() ? 0 : static_cast<int>(inputs[0].rows()); }
  int visible_dim() const { return static_cast<int>(initial_visible.size()); }
  // The sequences with the given indices, in that order.
  SequenceDataset Subset(const std::vector<int>& indices) const;
  // Empty when shapes agree and every number is finite; else what is wrong.
  std::string Validate() const;
};

struct InitOptions {
  int delay_steps = 3;  // k
  int state_dim = 32;   // n = visible + hidden
  int visible_dim = 2;
  int control_dim = 1;
  double gain = 1.0;         // W_j entries ~ N(0, gain^2 / ((k+1) n)): sum_j W_j has radius ~gain
  double input_scale = 1.0;  // typical |u|: W_u entries ~ N(0, (1 / input_scale)^2)
  uint64_t seed = 0;
};

// Small seeded random weights (portable normals), zero lag biases, and b_u chosen so that the
// rest window with u = 0 is a fixed point of the initial network: the network starts out
// exactly right at rest, and BPTT starts from dynamics that neither explode nor die out.
// rest_visible: the visible rest state (|entries| < 1); the hidden rest state is 0.
RnnWeights InitialWeights(const InitOptions& options, const Vector& rest_visible);

struct TrainingOptions {
  int epochs = 100;
  int batch_size = 128;
  double learning_rate = 1e-3;     // Adam step at epoch 1
  double final_learning_rate = 0;  // at the last epoch, geometric in between; <= 0: constant
  double beta1 = 0.9, beta2 = 0.999, epsilon = 1e-8;
  double gradient_clip = 0;  // max global gradient norm per batch; 0: no clipping
  bool keep_best = true;     // return the weights of the epoch with the best validation
  uint64_t seed = 0;         // shuffling
  int threads = 1;           // 1..; results do not depend on it
  // "" when the options are usable, else what is wrong (one line per problem).
  std::string Validate() const;
};

// Sequences per gradient shard (the unit of work of a thread).
constexpr int kShardColumns = 64;

struct EpochRecord {
  int epoch = 0, epochs = 0;   // 1-based
  double train_loss = 0;       // mean over the epoch's batches of the batch MSE (visible)
  double validation_rmse = 0;  // sqrt of the MSE over the whole open-loop rollout (NaN: no set)
  double learning_rate = 0;
  double seconds = 0;      // since training started
  double eta_seconds = 0;  // estimated time to the end
  bool best = false;       // the best validation so far
};

struct TrainingResult {
  RnnWeights weights;
  std::vector<EpochRecord> history;
  int best_epoch = 0;          // the epoch whose weights were returned
  double train_rmse = 0;       // of the returned weights over the whole training set
  double validation_rmse = 0;  // of the returned weights (NaN: no validation set)
  double seconds = 0;
};

using EpochCallback = std::function<void(const EpochRecord&)>;

// Trains from `initial`. validation may be empty (size 0). Throws std::invalid_argument when the
// options, the data or the weights do not fit together.
TrainingResult TrainRnn(const RnnWeights& initial, const SequenceDataset& train,
                        const SequenceDataset& validation, const TrainingOptions& options,
                        const EpochCallback& on_epoch = {});

// Mean squared error of the visible states over every step and sequence of data (the training
// loss). When gradient is not null it receives dLoss/dweights (same shapes as weights).
double SequenceLoss(const RnnWeights& weights, const SequenceDataset& data,
                    RnnWeights* gradient = nullptr, int threads = 1);

// sqrt(SequenceLoss): the multi-step (open-loop, whole-sequence) visible RMSE.
double MultiStepRmse(const RnnWeights& weights, const SequenceDataset& data, int threads = 1);

// Open-loop rollout of one control sequence (m x T) from the rest window: the n x T states
// x_1..x_T. For checks against the true system.
Matrix RolloutNetwork(const RnnWeights& weights, const Vector& rest_visible,
                      const Matrix& controls);

// tanh used by training (RnnFastTanh: vectorised; within kFastTanhMaxError = 1e-15 of tanh).
void TanhInPlace(Eigen::Ref<Matrix> values);

}  // namespace ddpd::train
