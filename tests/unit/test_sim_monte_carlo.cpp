// SPDX-License-Identifier: BSD-3-Clause
// ddpd simulate's core: a noiseless run of a policy on its own model reproduces the solve,
// seeded runs are reproducible whatever the thread count, and the noise has the paper's
// Wiener-process statistics.

#include <catch2/catch.hpp>
#include <cmath>

#include "ddpd/models/cstr.hpp"
#include "ddpd/models/euler_discretization.hpp"
#include "ddpd/models/linear_delayed.hpp"
#include "ddpd/models/quadratic_window_cost.hpp"
#include "ddpd/sim/monte_carlo.hpp"
#include "ddpd/sim/normal_stream.hpp"
#include "ddpd/solver/rollout.hpp"
#include "ddpd/solver/solver.hpp"

using namespace ddpd;

namespace {

// y = scale * x[0:dim] of a plant with plant_n states (dim <= plant_n), or padded with zeros.
class ScaledObservation final : public Observation {
 public:
  ScaledObservation(int plant_n, int dim, double scale)
      : plant_n_(plant_n), dim_(dim), scale_(scale) {}
  std::string name() const override { return "scaled"; }
  int plant_state_dim() const override { return plant_n_; }
  int dim() const override { return dim_; }
  void Map(ConstVectorRef x, VectorRef y, ObservationScratch*) const override {
    y.setZero();
    const int common = std::min(dim_, plant_n_);
    y.head(common) = scale_ * x.head(common);
  }
  void Jacobian(ConstVectorRef, MatrixRef jacobian, ObservationScratch*) const override {
    jacobian.setZero();
    for (int r = 0; r < std::min(dim_, plant_n_); ++r) jacobian(r, r) = scale_;
  }
  Vector RestValue() const override { return Vector::Zero(dim_); }

 private:
  int plant_n_, dim_;
  double scale_;
};

Problem Cstr(int k) {
  Problem p;
  p.dynamics = std::make_shared<EulerDiscretization>(std::make_shared<TwoStageCstr>(), 0.05, k);
  p.stage_cost =
      std::make_shared<QuadraticWindowCost>(Matrix::Identity(4, 4), 0.1 * Matrix::Identity(2, 2),
                                            Vector::Zero(4), CostWindow::kHistory, k);
  p.terminal_cost = std::make_shared<QuadraticWindowCost>(Matrix::Identity(4, 4), Matrix(0, 0),
                                                          Vector::Zero(4), CostWindow::kHistory, k);
  p.horizon = 100;
  p.time_step = 0.05;
  Vector x0(4);
  x0 << 0.15, -0.03, 0.1, 0.0;
  p.initial_history = x0.replicate(1, k + 1);
  return p;
}

ClosedLoopPolicy PolicyOf(const Solver& solver) {
  ClosedLoopPolicy policy;
  const int k = solver.trajectory().num_delays();
  policy.nominal_states =
      solver.trajectory().states.rightCols(solver.trajectory().states.cols() - k);
  policy.nominal_controls = solver.trajectory().controls;
  policy.gains = solver.policy().gains;
  return policy;
}

}  // namespace

TEST_CASE("zero noise on the solving model reproduces the solver's trajectory and cost") {
  const Problem problem = Cstr(10);
  Solver solver(problem, SolverOptions());
  const SolveSummary summary = solver.Solve(Matrix::Zero(2, 100));
  REQUIRE(summary.status == SolverStatus::kConverged);
  SimulationOptions options;
  options.samples = 3;
  const auto samples = SimulatePolicy(problem, PolicyOf(solver), options);
  for (const auto& s : samples) {
    REQUIRE(!s.diverged);
    // With x = xbar every feedback term is exactly zero, so the plant sees ubar and repeats
    // the solver's own arithmetic; 1e-12 is the issue's bound, the measured error is 0.
    CHECK(std::abs(s.cost - summary.final_cost) <= 1e-12 * summary.final_cost);
    CHECK((s.states - PolicyOf(solver).nominal_states).cwiseAbs().maxCoeff() <= 1e-12);
    CHECK((s.controls - solver.trajectory().controls).cwiseAbs().maxCoeff() <= 1e-12);
  }
}

TEST_CASE("seeded samples are identical across runs and thread counts") {
  const Problem problem = Cstr(10);
  Solver solver(problem, SolverOptions());
  solver.Solve(Matrix::Zero(2, 100));
  SimulationOptions options;
  options.samples = 24;
  options.seed = 42;
  options.noise_sigma = 0.01;
  options.threads = 1;
  const auto one = SimulatePolicy(problem, PolicyOf(solver), options);
  options.threads = 3;
  const auto three = SimulatePolicy(problem, PolicyOf(solver), options);
  options.seed = 43;
  const auto other_seed = SimulatePolicy(problem, PolicyOf(solver), options);
  for (int s = 0; s < options.samples; ++s) {
    CHECK(one[s].states == three[s].states);  // bit for bit
    CHECK(one[s].cost == three[s].cost);
  }
  CHECK(one[0].states != other_seed[0].states);
  CHECK(one[0].states != one[1].states);  // every sample has its own stream
}

TEST_CASE("noise on a pure integrator has standard deviation sigma sqrt(i dt)") {
  // x_{i+1} = x_i + 0 u + xi_i: x_i is a sum of i independent N(0, sigma^2 dt) draws.
  Problem p;
  p.dynamics = std::make_shared<LinearDelayedDynamics>(std::vector<Matrix>{Matrix::Identity(2, 2)},
                                                       Matrix::Zero(2, 1), Vector());
  p.stage_cost = std::make_shared<QuadraticWindowCost>(
      Matrix::Identity(2, 2), Matrix::Identity(1, 1), Vector::Zero(2), CostWindow::kCurrent, 0);
  p.terminal_cost = std::make_shared<QuadraticWindowCost>(Matrix::Zero(2, 2), Matrix(0, 0),
                                                          Vector::Zero(2), CostWindow::kCurrent, 0);
  p.horizon = 50;
  p.time_step = 0.02;
  p.initial_history = Matrix::Zero(2, 1);
  ClosedLoopPolicy open_loop;
  open_loop.nominal_states = Matrix::Zero(2, 51);
  open_loop.nominal_controls = Matrix::Zero(1, 50);
  open_loop.gains.assign(50, Matrix::Zero(1, 2));
  SimulationOptions options;
  options.samples = 4000;
  options.seed = 3;
  options.noise_sigma = 0.5;
  const auto samples = SimulatePolicy(p, open_loop, options);
  const StateStatistics stats = ComputeStatistics(samples);
  REQUIRE(stats.count == 4000);
  for (int i : {1, 10, 25, 50}) {
    const double expected = 0.5 * std::sqrt(i * 0.02);
    for (int r = 0; r < 2; ++r) {
      // The sample std of 4000 normals has relative standard error 1/sqrt(2 * 3999) = 1.1%;
      // 5% is 4.5 standard errors. The mean has standard error expected / sqrt(4000).
      CHECK(std::abs(stats.std_dev(r, i) / expected - 1.0) < 0.05);
      CHECK(std::abs(stats.mean(r, i)) < 4.5 * expected / std::sqrt(4000.0));
      CHECK(std::abs(stats.std_error(r, i) - stats.std_dev(r, i) / std::sqrt(4000.0)) < 1e-15);
    }
  }
  CHECK(stats.std_dev(0, 0) == 0.0);  // x_0 is given, not noisy
}

TEST_CASE("the normal stream has unit variance and is reproducible") {
  NormalStream a(5, 0), b(5, 0);
  double sum = 0, sum_sq = 0;
  const int count = 200000;
  for (int t = 0; t < count; ++t) {
    const double x = a.Next();
    REQUIRE(x == b.Next());
    sum += x;
    sum_sq += x * x;
  }
  // Standard errors: mean 1/sqrt(count) = 0.0022, variance sqrt(2/count) = 0.0032; 5 sigma.
  CHECK(std::abs(sum / count) < 0.011);
  CHECK(std::abs(sum_sq / count - 1.0) < 0.016);
}

TEST_CASE("a diverging plant is stopped and flagged, never propagated") {
  // Open-loop zero controls on the unstable CSTR with large noise blow up quickly.
  const Problem problem = Cstr(2);
  ClosedLoopPolicy open_loop;
  open_loop.nominal_states = Matrix::Zero(4, 101);
  open_loop.nominal_controls = Matrix::Zero(2, 100);
  open_loop.gains.assign(100, Matrix::Zero(2, 12));
  SimulationOptions options;
  options.samples = 8;
  options.noise_sigma = 5.0;
  options.divergence_bound = 10.0;
  const auto samples = SimulatePolicy(problem, open_loop, options);
  int diverged = 0;
  for (const auto& s : samples) {
    if (!s.diverged) continue;
    ++diverged;
    CHECK(s.steps_completed < 100);
    CHECK(s.states.col(s.steps_completed).lpNorm<Eigen::Infinity>() > 10.0);
    CHECK(s.cost == 0.0);
  }
  CHECK(diverged > 0);
}

TEST_CASE("feedback selection keeps only the chosen blocks and states") {
  ClosedLoopPolicy policy;
  policy.nominal_states = Matrix::Zero(3, 3);
  policy.nominal_controls = Matrix::Zero(2, 2);
  policy.gains.assign(2, Matrix::Ones(2, 9));  // k_p = 2, n = 3
  FeedbackSelection current_visible;
  current_visible.mode = FeedbackSelection::Mode::kSelected;
  current_visible.all_blocks = current_visible.all_states = false;
  current_visible.blocks = {0};
  current_visible.states = {0, 1};
  ClosedLoopPolicy selected = policy;
  ApplyFeedbackSelection(current_visible, selected);
  CHECK(selected.gains[1].sum() == 4.0);  // 2 rows x 2 states of block 0
  CHECK(selected.gains[1](0, 0) == 1.0);
  CHECK(selected.gains[1](0, 2) == 0.0);  // state 3 dropped
  CHECK(selected.gains[1](0, 3) == 0.0);  // block 1 dropped
  ClosedLoopPolicy none = policy;
  ApplyFeedbackSelection(FeedbackSelection{FeedbackSelection::Mode::kNone, true, true, {}, {}},
                         none);
  CHECK(none.gains[0].isZero());
}

TEST_CASE("through an observation map only the observed gain columns act") {
  // Plant: 2-state integrator x+ = x + B u. Policy: 3 states (2 observed + 1 hidden), 2 blocks.
  Problem plant;
  Matrix B(2, 1);
  B << 1.0, 0.5;
  plant.dynamics = std::make_shared<LinearDelayedDynamics>(
      std::vector<Matrix>{Matrix::Identity(2, 2)}, B, Vector());
  plant.stage_cost = std::make_shared<QuadraticWindowCost>(
      Matrix::Identity(2, 2), Matrix::Identity(1, 1), Vector::Zero(2), CostWindow::kCurrent, 0);
  plant.terminal_cost = std::make_shared<QuadraticWindowCost>(
      Matrix::Zero(2, 2), Matrix(0, 0), Vector::Zero(2), CostWindow::kCurrent, 0);
  plant.horizon = 3;
  plant.initial_history = Vector::Ones(2);  // x_0 = (1, 1)
  ClosedLoopPolicy policy;
  policy.nominal_states = Matrix::Zero(3, 4);  // observed nominal 0: the deviation is h(x)
  policy.nominal_controls = Matrix::Zero(1, 3);
  Matrix gain(1, 6);
  gain << 2.0, 3.0, 100.0, 1000.0, 1000.0, 1000.0;  // block 0: (2, 3, hidden 100); block 1 huge
  policy.gains.assign(3, gain);
  PlantObservation observation;
  observation.map = std::make_shared<ScaledObservation>(2, 2, 2.0);  // h(x) = 2x
  SimulationOptions options;
  const auto samples = SimulatePolicy(plant, policy, options, observation);
  // u_0 = K_0[:, 0:2] h(x_0) = 2*2 + 3*2 = 10 (no block 1 at i = 0: x_{-1} is history); the
  // hidden column (100) never acts.
  CHECK(samples[0].controls(0, 0) == 10.0);
  const Vector x1 = Vector::Ones(2) + B * 10.0;  // (11, 6)
  CHECK(samples[0].states.col(1) == x1);
  // u_1 = [2 3] 2 x_1 + [1000 1000] 2 x_0 = 2 (22 + 18) + 2000 (1 + 1)
  CHECK(samples[0].controls(0, 1) == 2.0 * (2 * 11 + 3 * 6) + 1000.0 * 2 * 2);
  PlantObservation too_wide;  // 4 observed coordinates, but the policy has 3 states
  too_wide.map = std::make_shared<ScaledObservation>(2, 4, 2.0);
  CHECK_THROWS_AS(SimulatePolicy(plant, policy, options, too_wide), std::invalid_argument);
  CHECK_THROWS_AS(SimulatePolicy(plant, policy, options), std::invalid_argument);  // 3 != 2, no map
}

TEST_CASE("CheckPolicyFitsPlant names each mismatch and passes a policy that fits") {
  const Problem plant = Cstr(2);
  ClosedLoopPolicy policy;
  policy.nominal_states = Matrix::Zero(4, plant.horizon + 1);
  policy.nominal_controls = Matrix::Zero(2, plant.horizon);
  policy.gains.assign(plant.horizon, Matrix::Zero(2, 4 * 3));
  CHECK(CheckPolicyFitsPlant(plant, policy).empty());
  CHECK(PolicyFitIssues(plant, policy).empty());
  auto fields = [&](const ClosedLoopPolicy& p, const PlantObservation& o,
                    const FeedbackSelection& f) {
    std::vector<std::string> names;
    for (const PolicyFitIssue& issue : PolicyFitIssues(plant, p, o, f))
      names.push_back(issue.field);
    return names;
  };
  using Fields = std::vector<std::string>;
  ClosedLoopPolicy wide = policy;  // n = 5 without an observation
  wide.nominal_states = Matrix::Zero(5, plant.horizon + 1);
  wide.gains.assign(plant.horizon, Matrix::Zero(2, 5 * 3));
  CHECK(fields(wide, {}, {}) == Fields{"problem.state_dim"});
  PlantObservation observed;  // ... which an observation of the plant's 4 states makes fit
  observed.map = std::make_shared<ScaledObservation>(4, 4, 1.0);
  CHECK(fields(wide, observed, {}).empty());
  PlantObservation wrong_plant;
  wrong_plant.map = std::make_shared<ScaledObservation>(2, 2, 1.0);
  CHECK(fields(wide, wrong_plant, {}) == Fields{"observation"});
  PlantObservation too_many;
  too_many.map = std::make_shared<ScaledObservation>(4, 6, 1.0);
  CHECK(fields(wide, too_many, {}) == Fields{"observation"});
  ClosedLoopPolicy short_one = policy;
  short_one.nominal_controls = Matrix::Zero(2, plant.horizon - 1);
  CHECK(fields(short_one, {}, {}) == Fields{"problem.horizon"});
  ClosedLoopPolicy three_controls = policy;
  three_controls.nominal_controls = Matrix::Zero(3, plant.horizon);
  CHECK(fields(three_controls, {}, {}) == Fields{"problem.control_dim"});
  FeedbackSelection blocks{FeedbackSelection::Mode::kSelected, false, true, {0, 3}, {}};
  CHECK(fields(policy, {}, blocks) ==
        Fields{"simulation.feedback.blocks"});  // the policy has j = 0..2
  blocks.blocks = {0, 2};
  CHECK(fields(policy, {}, blocks).empty());
  const std::string message = CheckPolicyFitsPlant(plant, three_controls);
  CHECK(message == "problem.control_dim: expected the plant's m = 2, found the policy's m = 3\n");
}

TEST_CASE("the solver's forward pass and the simulator apply one feedback law (same bits)") {
  // A closed-loop rollout at alpha around a nominal is a noiseless simulation of the policy
  // (ubar + alpha d, K) on the same model: both go through AddFeedback (solver/feedback_law.hpp),
  // so states and controls agree to the bit, not just to rounding.
  const Problem problem = Cstr(10);
  SolverOptions options;
  options.max_iterations = 3;  // a nominal that is not the optimum: deviations are not zero
  Solver solver(problem, options);
  solver.Solve(Matrix::Zero(2, problem.horizon));
  const Trajectory& nominal = solver.trajectory();
  const double alpha = 0.5;
  Trajectory candidate(problem);
  RolloutWorkspace ws(problem);
  REQUIRE(RolloutClosedLoop(problem, nominal, solver.policy(), alpha, candidate, ws));
  ClosedLoopPolicy policy = PolicyOf(solver);
  for (int i = 0; i < problem.horizon; ++i)
    policy.nominal_controls.col(i) =
        nominal.controls.col(i) + alpha * solver.policy().feedforward.col(i);
  const auto samples = SimulatePolicy(problem, policy, SimulationOptions());
  const int k = problem.num_delays();
  const Matrix candidate_states = candidate.states.rightCols(candidate.states.cols() - k);
  REQUIRE(!samples[0].diverged);
  CHECK(
      (candidate_states - nominal.states.rightCols(candidate_states.cols())).cwiseAbs().maxCoeff() >
      1e-6);
  CHECK(samples[0].states == candidate_states);  // exact
  CHECK(samples[0].controls == candidate.controls);
  CHECK(samples[0].cost == candidate.cost);
}
