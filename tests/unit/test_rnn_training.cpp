// SPDX-License-Identifier: BSD-3-Clause
// Training of the delayed recurrent network (train/rnn_trainer.hpp) and the pendulum data set
// (train/sequence_data.hpp): the BPTT gradient of the sequence loss against central
// differences for every kind of parameter, the loss decreasing on a small problem, the data
// generator deterministic and inside the observation range, training reproducible bit for bit
// (also with 1 vs 2 threads), and the initial weights at rest.

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <map>
#include <random>

#include "ddpd/models/pendulum_dynamics.hpp"
#include "ddpd/plants/pendulum_observation.hpp"
#include "ddpd/train/rnn_trainer.hpp"
#include "ddpd/train/sequence_data.hpp"

using namespace ddpd;
using namespace ddpd::train;

namespace {

Matrix Random(std::mt19937& rng, int rows, int cols, double lo, double hi) {
  std::uniform_real_distribution<double> dist(lo, hi);
  Matrix a(rows, cols);
  for (int c = 0; c < cols; ++c)
    for (int r = 0; r < rows; ++r) a(r, c) = dist(rng);
  return a;
}

RnnWeights RandomWeights(std::mt19937& rng, int k, int n, int v, int m) {
  RnnWeights w;
  w.delay_steps = k;
  w.state_dim = n;
  w.visible_dim = v;
  w.control_dim = m;
  for (int j = 0; j <= k; ++j) {
    w.lag_weights.push_back(Random(rng, n, n, -0.8, 0.8));
    w.lag_biases.push_back(Random(rng, n, 1, -0.5, 0.5));
  }
  w.input_weight = Random(rng, n, m, -0.8, 0.8);
  w.input_bias = Random(rng, n, 1, -0.5, 0.5);
  return w;
}

SequenceDataset RandomData(std::mt19937& rng, int sequences, int steps, int v, int m) {
  SequenceDataset d;
  d.initial_visible = Random(rng, v, 1, -0.9, 0.9);
  for (int i = 0; i < steps; ++i) {
    d.inputs.push_back(Random(rng, m, sequences, -2, 2));
    d.targets.push_back(Random(rng, v, sequences, -0.9, 0.9));
  }
  return d;
}

// Every parameter of w, in a fixed order, by reference.
std::vector<std::pair<std::string, double*>> Entries(RnnWeights& w) {
  std::vector<std::pair<std::string, double*>> out;
  for (int j = 0; j <= w.delay_steps; ++j) {
    for (Eigen::Index e = 0; e < w.lag_weights[j].size(); ++e)
      out.emplace_back("W_" + std::to_string(j), w.lag_weights[j].data() + e);
    for (Eigen::Index e = 0; e < w.lag_biases[j].size(); ++e)
      out.emplace_back("b_" + std::to_string(j), w.lag_biases[j].data() + e);
  }
  for (Eigen::Index e = 0; e < w.input_weight.size(); ++e)
    out.emplace_back("W_u", w.input_weight.data() + e);
  for (Eigen::Index e = 0; e < w.input_bias.size(); ++e)
    out.emplace_back("b_u", w.input_bias.data() + e);
  return out;
}

bool SameWeights(const RnnWeights& a, const RnnWeights& b) {
  if (a.lag_weights.size() != b.lag_weights.size()) return false;
  for (size_t j = 0; j < a.lag_weights.size(); ++j)
    if (a.lag_weights[j] != b.lag_weights[j] || a.lag_biases[j] != b.lag_biases[j]) return false;
  return a.input_weight == b.input_weight && a.input_bias == b.input_bias;
}

DataOptions SmallData() {
  DataOptions d;
  d.trajectories = 160;
  d.steps = 20;
  d.validation_fraction = 0.2;
  d.seed = 7;
  return d;
}

// The pendulum seen by its positions, as `ddpd train` builds it (io::BuildTrainingPlant).
struct PendulumPlant {
  explicit PendulumPlant(const PendulumParameters& p)
      : dynamics(p), observation(p.observation_scale) {}
  PlantUnderObservation View() const {
    return {&dynamics, Matrix::Zero(2, 1), dynamics.parameters().dt, &observation};
  }
  PendulumDynamics dynamics;
  PendulumPositionObservation observation;
};

SplitDataset GeneratePendulumDataset(const PendulumParameters& p, const DataOptions& d,
                                     const ExcitationOptions& e = {}) {
  return GenerateSequenceData(PendulumPlant(p).View(), e, d);
}

Vector PendulumRestVisible(const PendulumParameters& p) {
  return PendulumPositionObservation(p.observation_scale).RestValue();
}

}  // namespace

TEST_CASE("BPTT gradient of the sequence loss matches central differences for W_j, b_j, W_u, b_u") {
  std::mt19937 rng(42);
  // Tiny but complete: k = 2 (three lag blocks), 3 hidden units beside 2 visible, 2 controls,
  // 3 sequences of 7 steps, so gradients flow through several delays and the hidden units.
  const int k = 2, n = 5, v = 2, m = 2;
  RnnWeights w = RandomWeights(rng, k, n, v, m);
  const SequenceDataset data = RandomData(rng, 3, 7, v, m);
  RnnWeights gradient;
  SequenceLoss(w, data, &gradient);
  RnnWeights g = gradient;
  const auto params = Entries(w);
  const auto grads = Entries(g);
  REQUIRE(params.size() == static_cast<size_t>((k + 1) * (n * n + n) + n * m + n));
  std::map<std::string, int> checked;
  double worst = 0;
  for (size_t e = 0; e < params.size(); ++e) {
    double* value = params[e].second;
    const double saved = *value;
    // h = 1e-5: truncation error h^2/6 |f'''| ~ 2e-10 for the O(10) third derivatives of this
    // 7-step tanh recursion, rounding error eps |f| / h ~ 1e-11 (the loss is O(0.3)).
    const double h = 1e-5;
    *value = saved + h;
    const double up = SequenceLoss(w, data);
    *value = saved - h;
    const double down = SequenceLoss(w, data);
    *value = saved;
    const double numeric = (up - down) / (2 * h);
    const double analytic = *grads[e].second;
    const double error = std::abs(numeric - analytic);
    worst = std::max(worst, error);
    // 1e-8 absolute: 50x the measured worst difference (2e-10), while gradients are O(1e-3..1e-1)
    // and a wrong term (a missing delay, a sign, a lost hidden path) would be off by >= 1e-4.
    INFO(params[e].first << " entry " << e << ": analytic " << analytic << ", numeric " << numeric);
    CHECK(error < 1e-8);
    ++checked[params[e].first];
  }
  for (const char* kind : {"W_0", "W_1", "W_2", "b_0", "b_1", "b_2", "W_u", "b_u"})
    CHECK(checked[kind] > 0);
  INFO("largest difference " << worst);
  // The gradient is not trivially zero: every kind of parameter moves the loss.
  for (int j = 0; j <= k; ++j) {
    CHECK(g.lag_weights[j].norm() > 1e-4);
    CHECK(g.lag_biases[j].norm() > 1e-4);
  }
  CHECK(g.input_weight.norm() > 1e-4);
  CHECK(g.input_bias.norm() > 1e-4);
}

TEST_CASE("gradient and loss do not depend on the number of threads (several shards)") {
  std::mt19937 rng(3);
  const RnnWeights w = RandomWeights(rng, 1, 6, 2, 1);
  // 150 sequences: three shards of at most kShardColumns = 64.
  const SequenceDataset data = RandomData(rng, 150, 5, 2, 1);
  RnnWeights g1, g2;
  const double loss1 = SequenceLoss(w, data, &g1, 1);
  const double loss2 = SequenceLoss(w, data, &g2, 2);
  CHECK(loss1 == loss2);  // bit for bit: shards are summed in the same order
  CHECK(SameWeights(g1, g2));
  // And the multi-shard loss is the plain mean over all sequences.
  double sse = 0;
  for (int s = 0; s < data.size(); ++s) {
    Matrix u(1, data.steps());
    for (int i = 0; i < data.steps(); ++i) u(0, i) = data.inputs[i](0, s);
    const Matrix x = RolloutNetwork(w, data.initial_visible, u);
    for (int i = 0; i < data.steps(); ++i)
      sse += (x.col(i).head(2) - data.targets[i].col(s)).squaredNorm();
  }
  // Same numbers summed in another order: 1e-14 relative is ~100 roundings of 1e-16.
  CHECK(loss1 == Approx(sse / (data.size() * data.steps() * 2)).epsilon(1e-14));
}

TEST_CASE("initial weights make the rest window a fixed point at u = 0") {
  InitOptions o;
  o.delay_steps = 3;
  o.state_dim = 12;
  o.input_scale = 100;
  o.seed = 5;
  const Vector rest = PendulumRestVisible(PendulumParameters{});
  const RnnWeights w = InitialWeights(o, rest);
  REQUIRE(w.Validate().empty());
  const Matrix x = RolloutNetwork(w, rest, Matrix::Zero(1, 30));
  Vector expected = Vector::Zero(12);
  expected.head(2) = rest;
  // atanh then tanh of the same numbers: a few roundings, each magnified at most by
  // 1/(1 - 0.9^2) ~ 5 along the rollout.
  for (int i = 0; i < 30; ++i) CHECK((x.col(i) - expected).cwiseAbs().maxCoeff() < 1e-13);
  // Seeded: the same seed gives the same weights, another seed others.
  CHECK(SameWeights(w, InitialWeights(o, rest)));
  o.seed = 6;
  CHECK(!SameWeights(w, InitialWeights(o, rest)));
}

TEST_CASE("the pendulum data set is deterministic for a seed and inside the observation range") {
  const PendulumParameters p;
  const DataOptions o = SmallData();
  const ExcitationOptions e;
  const SplitDataset a = GeneratePendulumDataset(p, o), b = GeneratePendulumDataset(p, o);
  REQUIRE(a.train.size() == 128);
  REQUIRE(a.validation.size() == 32);
  REQUIRE(a.train.steps() == 20);
  CHECK(a.train_ids == b.train_ids);
  for (int i = 0; i < 20; ++i) {
    CHECK(a.train.inputs[i] == b.train.inputs[i]);
    CHECK(a.train.targets[i] == b.train.targets[i]);
    CHECK(a.validation.targets[i] == b.validation.targets[i]);
    // Positions only, scale (sin, -cos) with scale 0.9: strictly inside (-1, 1).
    CHECK(a.train.targets[i].cwiseAbs().maxCoeff() <= p.observation_scale);
    CHECK(a.validation.targets[i].cwiseAbs().maxCoeff() <= p.observation_scale);
    CHECK(a.train.inputs[i].cwiseAbs().maxCoeff() <= e.input_bound[0]);
  }
  // The visible pair lies on the circle of radius scale (positions, not velocities).
  for (int s = 0; s < a.train.size(); ++s)
    CHECK(a.train.targets[5].col(s).norm() == Approx(p.observation_scale).epsilon(1e-12));
  CHECK(a.train.initial_visible ==
        PendulumObservation(p, 0.0));  // the generic data starts from the observed rest
  // Validation and training trajectories are disjoint and together all of them.
  std::vector<int> all = a.train_ids;
  all.insert(all.end(), a.validation_ids.begin(), a.validation_ids.end());
  std::sort(all.begin(), all.end());
  for (int t = 0; t < o.trajectories; ++t) CHECK(all[t] == t);
  // Both kinds of input occur, in about the configured proportion. A sampled sinusoid obeys
  // u_{i+1} + u_{i-1} = 2 cos(w dt) u_i exactly (up to rounding); i.i.d. uniform samples do not.
  auto is_sinusoid = [](const Matrix& u) {
    const double c = (u(0, 2) + u(0, 0)) / (2 * u(0, 1));
    double worst = 0;
    for (int i = 2; i + 1 < u.cols(); ++i)
      worst = std::max(worst, std::abs(u(0, i + 1) + u(0, i - 1) - 2 * c * u(0, i)));
    // Rounding of sin() and of the products is ~1e-14 of the amplitude (<= 100); uniform
    // samples miss the recurrence by O(amplitude).
    return worst < 1e-9 * u.cwiseAbs().maxCoeff();
  };
  int sinusoids = 0;
  for (int t = 0; t < o.trajectories; ++t)
    sinusoids += is_sinusoid(ExcitationInputs(e, o, p.dt, t));
  // Binomial(160, 0.5): mean 80, standard deviation 6.3; 50..110 is beyond 4.7 sigma.
  CHECK(sinusoids > 50);
  CHECK(sinusoids < 110);
  bool swung = false;
  for (int i = 0; i < 20; ++i) swung = swung || a.train.targets[i].row(1).maxCoeff() > 0;
  CHECK(swung);
  // Another seed gives other data; the inputs of a trajectory do not depend on the count.
  DataOptions other = o;
  other.seed = 8;
  CHECK(GeneratePendulumDataset(p, other).train.inputs[3] != a.train.inputs[3]);
  other = o;
  other.trajectories = 10;
  CHECK(ExcitationInputs(e, other, p.dt, 4) == ExcitationInputs(e, o, p.dt, 4));
}

TEST_CASE("training decreases the loss on a small pendulum problem with a fixed seed") {
  const PendulumParameters p;
  const SplitDataset data = GeneratePendulumDataset(p, SmallData());
  InitOptions init;
  init.delay_steps = 2;
  init.state_dim = 10;
  init.input_scale = 100;
  init.seed = 1;
  const RnnWeights initial = InitialWeights(init, PendulumRestVisible(p));
  TrainingOptions o;
  o.epochs = 30;
  o.batch_size = 16;
  o.learning_rate = 5e-3;
  o.seed = 1;
  int calls = 0;
  const TrainingResult r =
      TrainRnn(initial, data.train, data.validation, o, [&](const EpochRecord& e) {
        ++calls;
        CHECK(e.epoch == calls);
        CHECK(std::isfinite(e.train_loss));
        CHECK(e.eta_seconds >= 0);
      });
  CHECK(calls == 30);
  REQUIRE(r.history.size() == 30);
  const double before_train = MultiStepRmse(initial, data.train);
  const double before_validation = MultiStepRmse(initial, data.validation);
  INFO("train RMSE " << before_train << " -> " << r.train_rmse << ", validation "
                     << before_validation << " -> " << r.validation_rmse);
  // Measured: train RMSE 0.46 -> 0.15 and validation 0.41 -> 0.17 here; halving leaves room for
  // other compilers' rounding while failing if training does not learn.
  CHECK(r.train_rmse < 0.5 * before_train);
  CHECK(r.validation_rmse < 0.5 * before_validation);
  CHECK(r.history.back().train_loss < 0.5 * r.history.front().train_loss);
  // keep = best: the returned weights are those of the best validation epoch.
  double best = INFINITY;
  for (const auto& e : r.history) best = std::min(best, e.validation_rmse);
  CHECK(r.validation_rmse == best);
  CHECK(r.history[r.best_epoch - 1].validation_rmse == best);
}

TEST_CASE("a training run is reproducible bit for bit, also with 1 vs 2 threads") {
  const PendulumParameters p;
  const SplitDataset data = GeneratePendulumDataset(p, SmallData());
  InitOptions init;
  init.delay_steps = 1;
  init.state_dim = 6;
  init.input_scale = 100;
  const RnnWeights initial = InitialWeights(init, PendulumRestVisible(p));
  TrainingOptions o;
  o.epochs = 4;
  o.batch_size = 128;  // two shards per batch, so two threads really split the work
  o.learning_rate = 3e-3;
  o.final_learning_rate = 1e-3;
  o.gradient_clip = 0.05;
  o.seed = 11;
  const TrainingResult a = TrainRnn(initial, data.train, data.validation, o);
  const TrainingResult b = TrainRnn(initial, data.train, data.validation, o);
  o.threads = 2;
  const TrainingResult c = TrainRnn(initial, data.train, data.validation, o);
  CHECK(SameWeights(a.weights, b.weights));
  CHECK(SameWeights(a.weights, c.weights));
  CHECK(a.validation_rmse == c.validation_rmse);
  for (size_t e = 0; e < a.history.size(); ++e)
    CHECK(a.history[e].train_loss == c.history[e].train_loss);
  // The shuffling seed matters (so the test above is not vacuous).
  o.seed = 12;
  CHECK(!SameWeights(a.weights, TrainRnn(initial, data.train, data.validation, o).weights));
}

TEST_CASE("bad training inputs are rejected with a reason, not a crash") {
  const PendulumParameters p;
  const SplitDataset data = GeneratePendulumDataset(p, SmallData());
  InitOptions init;
  init.state_dim = 4;
  init.input_scale = 100;
  const RnnWeights w = InitialWeights(init, PendulumRestVisible(p));
  TrainingOptions o;
  o.learning_rate = -1;
  CHECK_THROWS_WITH(TrainRnn(w, data.train, data.validation, o), Catch::Contains("learning_rate"));
  RnnWeights wrong = w;
  wrong.visible_dim = 3;
  CHECK_THROWS_WITH(SequenceLoss(wrong, data.train), Catch::Contains("visible"));
  DataOptions d = SmallData();
  d.validation_fraction = 1.5;
  CHECK_THROWS_WITH(GeneratePendulumDataset(p, d), Catch::Contains("validation_fraction"));
}
