// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/train/rnn_trainer.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "ddpd/core/parallel_for.hpp"
#include "ddpd/models/rnn_forward.hpp"
#include "ddpd/sim/normal_stream.hpp"

namespace ddpd::train {
namespace {

// The parameters with the k+1 lag blocks stacked: Ws = [W_0; ...; W_k] ((k+1)n x n) and
// bs = [b_0; ...; b_k], so that one GEMM gives every lag block's pre-activation of a state.
struct Params {
  Matrix Ws;
  Vector bs;
  Matrix Wu;
  Vector bu;

  static Params From(const RnnWeights& w) {
    const int n = w.state_dim, blocks = w.delay_steps + 1;
    Params p;
    p.Ws.resize(blocks * n, n);
    p.bs.resize(blocks * n);
    for (int j = 0; j < blocks; ++j) {
      p.Ws.middleRows(j * n, n) = w.lag_weights[j];
      p.bs.segment(j * n, n) = w.lag_biases[j];
    }
    p.Wu = w.input_weight;
    p.bu = w.input_bias;
    return p;
  }
  void To(RnnWeights& w) const {
    const int n = w.state_dim, blocks = w.delay_steps + 1;
    w.lag_weights.resize(blocks);
    w.lag_biases.resize(blocks);
    for (int j = 0; j < blocks; ++j) {
      w.lag_weights[j] = Ws.middleRows(j * n, n);
      w.lag_biases[j] = bs.segment(j * n, n);
    }
    w.input_weight = Wu;
    w.input_bias = bu;
  }
  void SetZeroLike(const Params& other) {
    Ws.setZero(other.Ws.rows(), other.Ws.cols());
    bs.setZero(other.bs.size());
    Wu.setZero(other.Wu.rows(), other.Wu.cols());
    bu.setZero(other.bu.size());
  }
  void Add(const Params& other) {
    Ws += other.Ws;
    bs += other.bs;
    Wu += other.Wu;
    bu += other.bu;
  }
  void Scale(double s) {
    Ws *= s;
    bs *= s;
    Wu *= s;
    bu *= s;
  }
  double SquaredNorm() const {
    return Ws.squaredNorm() + bs.squaredNorm() + Wu.squaredNorm() + bu.squaredNorm();
  }
};

// Forward (and backward) pass of one shard of sequences. Column block c of X holds the states at
// time c - k of every sequence of the shard (c = 0..k: the initial window); column block c of A
// holds tanh(Ws x_{c-k} + bs) for c = 0..T+k-1. With a gradient, column block i of Y is
// overwritten by the loss's gradient with respect to the visible part of x_{i+1} once the error
// is summed, and the backward pass carries dLoss/dx of one time (g_) instead of a buffer of all.
class ShardWork {
 public:
  // Sum of squared visible errors of the sequences data[indices[0..count-1]]. With gradient,
  // adds d(scale * sum)/dparams to *gradient (which must be zero-shaped like params).
  double SquaredError(const Params& p, const SequenceDataset& data, const int* indices, int count,
                      double scale, Params* gradient) {
    const int n = static_cast<int>(p.Ws.cols());
    const int blocks = static_cast<int>(p.Ws.rows()) / n, k = blocks - 1;
    const int v = data.visible_dim(), m = data.control_dim(), T = data.steps(), B = count;
    U_.resize(m, B * T);
    Y_.resize(v, B * T);
    for (int i = 0; i < T; ++i)
      for (int b = 0; b < B; ++b) {
        U_.col(i * B + b) = data.inputs[i].col(indices[b]);
        Y_.col(i * B + b) = data.targets[i].col(indices[b]);
      }
    X_.resize(n, B * (T + k + 1));
    A_.resize(blocks * n, B * (T + k));
    Vector rest = Vector::Zero(n);
    rest.head(v) = data.initial_visible;
    for (int c = 0; c <= k; ++c) X_.middleCols(c * B, B) = rest.replicate(1, B);
    for (int c = 0; c < k; ++c) LagActivations(p, c, B);
    double sse = 0;
    for (int i = 0; i < T; ++i) {
      const int c = i + k;
      LagActivations(p, c, B);
      RnnOutput(
          RnnTanh::kFast, p.Wu, p.bu, U_.middleCols(i * B, B), blocks,
          [&](int j) { return A_.block(j * n, (c - j) * B, n, B); }, X_.middleCols((c + 1) * B, B));
      auto target = Y_.middleCols(i * B, B);
      const auto error = X_.block(0, (c + 1) * B, v, B) - target;
      sse += error.squaredNorm();
      if (gradient) target = 2.0 * scale * error;  // entry by entry: reads what it overwrites
    }
    if (!gradient) return sse;

    // g_ = dLoss/dx_{c+1} at the top of step c: the error term of x_{c+1} (Y_ block c - k) plus,
    // for c + 1 > k, the lag blocks' Ws^T D_ of step c + 1.
    dS_.resize(n, B * T);
    D_.resize(blocks * n, B);
    g_.resize(n, B);
    g_.bottomRows(n - v).setZero();
    g_.topRows(v) = Y_.middleCols((T - 1) * B, B);
    for (int c = T + k - 1; c >= 0; --c) {
      if (c >= k) {  // step i = c - k produced x_{c+1}; its gradient is complete now
        const int i = c - k;
        auto ds = dS_.middleCols(i * B, B);
        const auto x = X_.middleCols((c + 1) * B, B).array();
        ds = (g_.array() * (1.0 - x * x)).matrix();
        gradient->Wu.noalias() += ds * U_.middleCols(i * B, B).transpose();
        gradient->bu += ds.rowwise().sum();
      }
      // Block j of A_c fed step i = c - k + j.
      bool any = false;
      for (int j = 0; j < blocks; ++j) {
        const int i = c - k + j;
        auto d = D_.middleRows(j * n, n);
        if (i < 0 || i >= T) {
          d.setZero();
          continue;
        }
        const auto a = A_.block(j * n, c * B, n, B).array();
        d = (dS_.middleCols(i * B, B).array() * (1.0 - a * a)).matrix();
        any = true;
      }
      if (c <= k && !any) continue;  // nothing flows into the given window
      if (any) {
        const auto x = X_.middleCols(c * B, B);
        gradient->Ws.noalias() += D_ * x.transpose();
        gradient->bs += D_.rowwise().sum();
      }
      if (c > k) {  // dLoss/dx_c for step c - 1 (the given window x_0..x_{-k} needs none)
        if (any) {
          g_.noalias() = p.Ws.transpose() * D_;
        } else {
          g_.setZero();
        }
        g_.topRows(v) += Y_.middleCols((c - k - 1) * B, B);
      }
    }
    return sse;
  }

  // n x B states x_1..x_T of the last SquaredError (column block i-1 = time i).
  Matrix States(int n, int B, int T, int k) const {
    return X_.middleCols((k + 1) * B, T * B).topRows(n);
  }

 private:
  void LagActivations(const Params& p, int c, int B) {
    RnnLagActivation(RnnTanh::kFast, p.Ws, p.bs, X_.middleCols(c * B, B), A_.middleCols(c * B, B));
  }

  Matrix U_, Y_, X_, A_, dS_, D_, g_;
};

// A set of shards computed by up to `threads` threads, summed in shard order.
class ShardedPass {
 public:
  ShardedPass(const Params& shape, int threads) : threads_(std::max(1, threads)) {
    shape_.SetZeroLike(shape);
  }

  // Mean-normalised loss of data[indices]: sum of squared errors / (count * T * v); with
  // gradient, its gradient.
  double Loss(const Params& p, const SequenceDataset& data, const std::vector<int>& indices,
              Params* gradient) {
    const int count = static_cast<int>(indices.size());
    const int shards = (count + kShardColumns - 1) / kShardColumns;
    const int threads = WorkerCount(threads_, shards);
    if (static_cast<int>(work_.size()) < threads) work_.resize(threads);
    if (gradient && static_cast<int>(grads_.size()) < shards) grads_.resize(shards);
    sse_.assign(shards, 0.0);
    const double denominator = static_cast<double>(count) * data.steps() * data.visible_dim();
    const double scale = 1.0 / denominator;
    auto run_shard = [&](int s, ShardWork& work) {
      const int begin = s * kShardColumns, size = std::min(kShardColumns, count - begin);
      Params* g = nullptr;
      if (gradient) {
        grads_[s].SetZeroLike(shape_);
        g = &grads_[s];
      }
      sse_[s] = work.SquaredError(p, data, indices.data() + begin, size, scale, g);
    };
    // Workspaces per worker, gradients per shard: the sum below does not depend on threads.
    RunWorkers(threads, [&](int t) {
      for (int s = t; s < shards; s += threads) run_shard(s, work_[t]);
    });
    double sse = 0;
    for (int s = 0; s < shards; ++s) sse += sse_[s];
    if (gradient) {
      gradient->SetZeroLike(shape_);
      for (int s = 0; s < shards; ++s) gradient->Add(grads_[s]);
    }
    return sse / denominator;
  }

 private:
  int threads_;
  Params shape_;
  std::vector<ShardWork> work_;
  std::vector<Params> grads_;
  std::vector<double> sse_;
};

std::vector<int> Iota(int count) {
  std::vector<int> indices(count);
  for (int i = 0; i < count; ++i) indices[i] = i;
  return indices;
}

void CheckFits(const RnnWeights& w, const SequenceDataset& data, const std::string& what) {
  if (const std::string why = w.Validate(); !why.empty())
    throw std::invalid_argument("weights: " + why);
  if (const std::string why = data.Validate(); !why.empty())
    throw std::invalid_argument(what + ": " + why);
  if (data.size() == 0) return;
  if (data.control_dim() != w.control_dim || data.visible_dim() != w.visible_dim)
    throw std::invalid_argument(
        what + ": has " + std::to_string(data.control_dim()) + " controls and " +
        std::to_string(data.visible_dim()) + " visible states; the network has " +
        std::to_string(w.control_dim) + " and " + std::to_string(w.visible_dim));
}

// One Adam moment pair per parameter array.
struct Adam {
  Params m, v;
  long long t = 0;
  void Step(Params& p, const Params& g, double lr, const TrainingOptions& o) {
    ++t;
    const double c1 = 1.0 - std::pow(o.beta1, static_cast<double>(t));
    const double c2 = 1.0 - std::pow(o.beta2, static_cast<double>(t));
    auto update = [&](auto& param, auto& mean, auto& var, const auto& grad) {
      mean = o.beta1 * mean + (1.0 - o.beta1) * grad;
      var = (o.beta2 * var.array() + (1.0 - o.beta2) * grad.array().square()).matrix();
      param.array() -= lr * (mean.array() / c1) / ((var.array() / c2).sqrt() + o.epsilon);
    };
    update(p.Ws, m.Ws, v.Ws, g.Ws);
    update(p.bs, m.bs, v.bs, g.bs);
    update(p.Wu, m.Wu, v.Wu, g.Wu);
    update(p.bu, m.bu, v.bu, g.bu);
  }
};

}  // namespace

UniformStream::UniformStream(uint64_t seed, uint64_t stream)
    : bits_(seed, stream, 0xD1B54A32D192ED03ull) {}

double UniformStream::Next() { return bits_.UniformClosedOpen(); }

uint64_t UniformStream::Below(uint64_t count) {
  const auto value = static_cast<uint64_t>(Next() * static_cast<double>(count));
  return std::min(value, count - 1);
}

SequenceDataset SequenceDataset::Subset(const std::vector<int>& indices) const {
  SequenceDataset out;
  out.initial_visible = initial_visible;
  const int count = static_cast<int>(indices.size());
  for (int i = 0; i < steps(); ++i) {
    Matrix u(inputs[i].rows(), count), y(targets[i].rows(), count);
    for (int s = 0; s < count; ++s) {
      u.col(s) = inputs[i].col(indices[s]);
      y.col(s) = targets[i].col(indices[s]);
    }
    out.inputs.push_back(std::move(u));
    out.targets.push_back(std::move(y));
  }
  return out;
}

std::string SequenceDataset::Validate() const {
  std::ostringstream why;
  if (inputs.size() != targets.size()) why << "inputs and targets have different step counts; ";
  if (visible_dim() < 1) why << "no visible states; ";
  if (!initial_visible.allFinite() || (initial_visible.array().abs() >= 1.0).any())
    why << "the initial visible state must be finite and inside (-1, 1); ";
  for (size_t i = 0; i < inputs.size() && i < targets.size(); ++i) {
    if (inputs[i].cols() != size() || targets[i].cols() != size() ||
        inputs[i].rows() != control_dim() || targets[i].rows() != visible_dim()) {
      why << "step " << i << " has the wrong shape; ";
      break;
    }
    if (!inputs[i].allFinite() || !targets[i].allFinite()) {
      why << "step " << i << " holds a non-finite number; ";
      break;
    }
  }
  return why.str();
}

void TanhInPlace(Eigen::Ref<Matrix> values) {
  // RnnFastTanh (rnn_forward.hpp): Eigen 3.4 vectorises no tanh for doubles, and tanh
  // dominated the cost of training.
  RnnTanhInPlace(RnnTanh::kFast, values);
}

RnnWeights InitialWeights(const InitOptions& o, const Vector& rest_visible) {
  if (o.delay_steps < 0 || o.state_dim < 1 || o.control_dim < 1 || o.visible_dim < 1 ||
      o.visible_dim > o.state_dim || rest_visible.size() != o.visible_dim ||
      (rest_visible.array().abs() >= 1.0).any() || !(o.gain >= 0) || !(o.input_scale > 0))
    throw std::invalid_argument("InitialWeights: inconsistent sizes or scales");
  const int n = o.state_dim, m = o.control_dim, blocks = o.delay_steps + 1;
  NormalStream normal(o.seed, 0x5eed);
  auto random = [&](int rows, int cols, double sigma) {
    Matrix a(rows, cols);
    for (int c = 0; c < cols; ++c)
      for (int r = 0; r < rows; ++r) a(r, c) = sigma * normal.Next();
    return a;
  };
  RnnWeights w;
  w.delay_steps = o.delay_steps;
  w.state_dim = n;
  w.visible_dim = o.visible_dim;
  w.control_dim = m;
  const double sigma = o.gain / std::sqrt(static_cast<double>(blocks) * n);
  for (int j = 0; j < blocks; ++j) {
    w.lag_weights.push_back(random(n, n, sigma));
    w.lag_biases.push_back(Vector::Zero(n));
  }
  w.input_weight = random(n, m, 1.0 / o.input_scale);
  Vector rest = Vector::Zero(n);
  rest.head(o.visible_dim) = rest_visible;
  // x_rest = tanh(b_u + sum_j tanh(W_j x_rest + b_j)) at u = 0.
  Vector inner = Vector::Zero(n);
  for (int j = 0; j < blocks; ++j)
    inner += (w.lag_weights[j] * rest + w.lag_biases[j]).array().tanh().matrix();
  w.input_bias = rest.array().atanh().matrix() - inner;
  return w;
}

std::string TrainingOptions::Validate() const {
  std::ostringstream why;
  if (epochs < 1) why << "epochs must be >= 1\n";
  if (batch_size < 1) why << "batch_size must be >= 1\n";
  if (!(learning_rate > 0) || !std::isfinite(learning_rate)) why << "learning_rate must be > 0\n";
  if (!std::isfinite(final_learning_rate)) why << "final_learning_rate must be finite\n";
  if (!(beta1 >= 0 && beta1 < 1)) why << "beta1 must be in [0, 1)\n";
  if (!(beta2 >= 0 && beta2 < 1)) why << "beta2 must be in [0, 1)\n";
  if (!(epsilon > 0)) why << "epsilon must be > 0\n";
  if (!(gradient_clip >= 0)) why << "gradient_clip must be >= 0\n";
  if (threads < 1) why << "threads must be >= 1\n";
  return why.str();
}

double SequenceLoss(const RnnWeights& weights, const SequenceDataset& data, RnnWeights* gradient,
                    int threads) {
  CheckFits(weights, data, "data");
  if (data.size() == 0) throw std::invalid_argument("data: no sequences");
  const Params p = Params::From(weights);
  ShardedPass pass(p, threads);
  Params g;
  const double loss = pass.Loss(p, data, Iota(data.size()), gradient ? &g : nullptr);
  if (gradient) {
    *gradient = weights;
    g.To(*gradient);
  }
  return loss;
}

double MultiStepRmse(const RnnWeights& weights, const SequenceDataset& data, int threads) {
  return std::sqrt(SequenceLoss(weights, data, nullptr, threads));
}

Matrix RolloutNetwork(const RnnWeights& weights, const Vector& rest_visible,
                      const Matrix& controls) {
  SequenceDataset one;
  one.initial_visible = rest_visible;
  for (Eigen::Index i = 0; i < controls.cols(); ++i) {
    one.inputs.push_back(controls.col(i));
    one.targets.push_back(Matrix::Zero(rest_visible.size(), 1));
  }
  CheckFits(weights, one, "controls");
  const Params p = Params::From(weights);
  ShardWork work;
  const int index = 0, T = static_cast<int>(controls.cols());
  work.SquaredError(p, one, &index, 1, 1.0, nullptr);
  return work.States(weights.state_dim, 1, T, weights.delay_steps);
}

TrainingResult TrainRnn(const RnnWeights& initial, const SequenceDataset& train,
                        const SequenceDataset& validation, const TrainingOptions& o,
                        const EpochCallback& on_epoch) {
  if (const std::string why = o.Validate(); !why.empty()) throw std::invalid_argument(why);
  CheckFits(initial, train, "training data");
  CheckFits(initial, validation, "validation data");
  if (train.size() == 0) throw std::invalid_argument("training data: no sequences");
  if (validation.size() > 0 && validation.steps() != train.steps())
    throw std::invalid_argument(
        "validation data: a different number of steps than the training data");
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };

  Params p = Params::From(initial), g, best = p;
  Adam adam;
  adam.m.SetZeroLike(p);
  adam.v.SetZeroLike(p);
  ShardedPass pass(p, o.threads);
  const bool has_validation = validation.size() > 0;
  const std::vector<int> all_validation = Iota(validation.size());
  std::vector<int> order = Iota(train.size());
  TrainingResult result;
  double best_rmse = std::numeric_limits<double>::infinity();
  const int batch = std::min(o.batch_size, train.size());
  for (int epoch = 1; epoch <= o.epochs; ++epoch) {
    const double lr =
        o.final_learning_rate > 0 && o.epochs > 1
            ? o.learning_rate * std::pow(o.final_learning_rate / o.learning_rate,
                                         static_cast<double>(epoch - 1) / (o.epochs - 1))
            : o.learning_rate;
    // Fisher-Yates with a stream of its own per epoch.
    UniformStream shuffle(o.seed, static_cast<uint64_t>(epoch));
    for (int i = train.size() - 1; i > 0; --i)
      std::swap(order[i], order[shuffle.Below(static_cast<uint64_t>(i) + 1)]);
    double loss_sum = 0;
    int batches = 0;
    std::vector<int> indices;
    for (int begin = 0; begin < train.size(); begin += batch) {
      const int end = std::min(train.size(), begin + batch);
      indices.assign(order.begin() + begin, order.begin() + end);
      loss_sum += pass.Loss(p, train, indices, &g);
      ++batches;
      if (o.gradient_clip > 0) {
        const double norm = std::sqrt(g.SquaredNorm());
        if (norm > o.gradient_clip) g.Scale(o.gradient_clip / norm);
      }
      adam.Step(p, g, lr, o);
    }
    EpochRecord record;
    record.epoch = epoch;
    record.epochs = o.epochs;
    record.train_loss = loss_sum / batches;
    record.learning_rate = lr;
    record.validation_rmse = has_validation
                                 ? std::sqrt(pass.Loss(p, validation, all_validation, nullptr))
                                 : std::numeric_limits<double>::quiet_NaN();
    // With no validation set, "best" is the last epoch.
    const double score = has_validation ? record.validation_rmse : -epoch;
    if (std::isfinite(score) && score < best_rmse) {
      best_rmse = score;
      record.best = true;
      result.best_epoch = epoch;
      if (o.keep_best) best = p;
    }
    record.seconds = elapsed();
    record.eta_seconds = record.seconds / epoch * (o.epochs - epoch);
    result.history.push_back(record);
    if (on_epoch) on_epoch(record);
  }
  if (!o.keep_best || result.best_epoch == 0) {
    best = p;
    result.best_epoch = o.epochs;
  }
  result.weights = initial;
  best.To(result.weights);
  result.train_rmse = std::sqrt(pass.Loss(best, train, Iota(train.size()), nullptr));
  result.validation_rmse = has_validation
                               ? std::sqrt(pass.Loss(best, validation, all_validation, nullptr))
                               : std::numeric_limits<double>::quiet_NaN();
  result.seconds = elapsed();
  return result;
}

}  // namespace ddpd::train
