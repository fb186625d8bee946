// SPDX-License-Identifier: BSD-3-Clause
// Linear-quadratic delayed problems are solved exactly by one iteration of DDP with mu = 0 and
// alpha = 1 tried first (docs/algorithm.md, "Regularisation"). The optimum is computed here
// independently of the library by a condensed batch solve:
//   x = G U + h  (simulated here from unit inputs),   J(U) = 1/2 U^T H U + g^T U + const,
//   U* = -H^{-1} g,  J* = J(U*),
// including the constant cost of history states before time 0.

#include <Eigen/Cholesky>
#include <catch2/catch.hpp>

#include "ddpd/solver/solver.hpp"
#include "test_helpers.hpp"

namespace ddpd {
namespace test {
namespace {

// Last window block each cost sums over.
int LastBlock(const LinearQuadraticData& d) { return d.window == CostWindow::kHistory ? d.k : 0; }

// J written literally as the sum over stages of the window cost plus the terminal cost.
double DirectCost(const LinearQuadraticData& d, const Matrix& controls) {
  const Matrix x = SimulateLinear(d, controls);
  auto term = [&](const Matrix& W, int t) {
    const Vector e = x.col(t + d.k) - d.target;
    return 0.5 * e.dot(W * e);
  };
  double J = 0;
  for (int i = 0; i < d.horizon; ++i) {
    for (int j = 0; j <= LastBlock(d); ++j) J += term(d.state_weight, i - j);
    J += 0.5 * controls.col(i).dot(d.control_weight * controls.col(i));
  }
  for (int j = 0; j <= LastBlock(d); ++j) J += term(d.terminal_weight, d.horizon - j);
  return J;
}

struct BatchSolution {
  Matrix controls;       // U*, m x N
  double cost = 0;       // J(U*) from the quadratic form
  double condition = 0;  // of H (estimate)
};

BatchSolution SolveCondensed(const LinearQuadraticData& d) {
  const int n = d.n, m = d.m, N = d.horizon, k = d.k, size = m * N;
  const Matrix h = SimulateLinear(d, Matrix::Zero(m, N));
  std::vector<Matrix> G(N + 1 + k, Matrix::Zero(n, size));  // dx_t / dU, column t + k
  for (int c = 0; c < size; ++c) {
    Matrix unit = Matrix::Zero(m, N);
    unit(c % m, c / m) = 1.0;
    const Matrix x = SimulateLinear(d, unit);
    for (int t = 1; t <= N; ++t) G[t + k].col(c) = x.col(t + k) - h.col(t + k);
  }
  // Weight on x_t: P once per stage window that contains t, P_N if the terminal window does.
  Matrix H = Matrix::Zero(size, size);
  Vector g = Vector::Zero(size);
  double constant = 0;
  for (int t = -k; t <= N; ++t) {
    Matrix W = Matrix::Zero(n, n);
    for (int i = std::max(0, t); i <= std::min(N - 1, t + LastBlock(d)); ++i) W += d.state_weight;
    if (t >= N - LastBlock(d)) W += d.terminal_weight;
    const Vector e = h.col(t + k) - d.target;
    H += G[t + k].transpose() * W * G[t + k];
    g += G[t + k].transpose() * (W * e);
    constant += 0.5 * e.dot(W * e);  // t <= 0: the history terms, constants that stay in J
  }
  for (int i = 0; i < N; ++i) H.block(i * m, i * m, m, m) += d.control_weight;
  H = 0.5 * (H + H.transpose());

  const Eigen::LDLT<Matrix> ldlt(H);
  REQUIRE(ldlt.info() == Eigen::Success);
  const Vector U = ldlt.solve(-g);
  BatchSolution s;
  s.controls = Eigen::Map<const Matrix>(U.data(), m, N);
  s.cost = 0.5 * U.dot(H * U) + g.dot(U) + constant;
  s.condition = 1.0 / ldlt.rcond();  // LAPACK-style 1-norm estimate
  return s;
}

TEST_CASE("condensed batch reference agrees with the literal cost sum", "[lq][reference]") {
  // Guards the reference itself: the quadratic form and the literal sum are two independent
  // evaluations of J, at the optimum and at a random point.
  const int k = GENERATE(0, 1, 3);
  const CostWindow window = GENERATE(CostWindow::kHistory, CostWindow::kCurrent);
  std::mt19937 rng(1000 + 10 * k + static_cast<int>(window));
  const LinearQuadraticData d = MakeLinearQuadratic(rng, 3, 2, k, 15, window);
  const BatchSolution s = SolveCondensed(d);
  // Sums of ~100 O(1..10) terms evaluated in different orders: ~1e-14 relative.
  CHECK(RelativeDifference(DirectCost(d, s.controls), s.cost) < 1e-12);
  // U* is a stationary point: J(U* + e) - J* = 1/2 e^T H e > 0 for any e; check a few.
  for (int trial = 0; trial < 3; ++trial) {
    const Matrix e = 1e-3 * RandomMatrix(rng, d.m, d.horizon);
    CHECK(DirectCost(d, s.controls + e) > s.cost);
  }
  // And the library's own cost of the same controls (its history terms included) is the same.
  const Trajectory traj = RolloutControls(d.problem, s.controls);
  CHECK(RelativeDifference(traj.cost, s.cost) < 1e-12);  // same reason as above
}

struct LqCase {
  int k;
  CostWindow window;
  std::vector<int> zero_lags;
  int horizon = 15;
};

TEST_CASE("one DDP iteration solves a linear-quadratic delayed problem exactly", "[lq]") {
  const LqCase c =
      GENERATE(LqCase{0, CostWindow::kHistory, {}}, LqCase{0, CostWindow::kCurrent, {}},
               LqCase{1, CostWindow::kHistory, {}}, LqCase{1, CostWindow::kCurrent, {}},
               LqCase{3, CostWindow::kHistory, {}}, LqCase{3, CostWindow::kCurrent, {}},
               // an inactive lag in the middle; a pure delay (block 0 inactive)
               LqCase{3, CostWindow::kHistory, {1}}, LqCase{3, CostWindow::kCurrent, {0}},
               // no active state block at all: x_{i+1} = B u_i + c
               LqCase{0, CostWindow::kHistory, {0}},
               // horizon shorter than the window: the terminal window reaches into
               // the history
               LqCase{3, CostWindow::kHistory, {}, 2});
  const Backend backend = GENERATE(Backend::kStructured, Backend::kDense);
  const Method method = GENERATE(Method::kDdp, Method::kIlqr);  // identical on LQ: f_zz = 0
  INFO("k = " << c.k << ", " << (c.window == CostWindow::kHistory ? "history" : "current")
              << " window, " << c.zero_lags.size() << " zero lags, N = " << c.horizon
              << ", backend " << ToString(backend) << ", method " << ToString(method));

  std::mt19937 rng(2000 + 10 * c.k + static_cast<int>(c.window) + 100 * c.zero_lags.size());
  const LinearQuadraticData d =
      MakeLinearQuadratic(rng, 3, 2, c.k, c.horizon, c.window, c.zero_lags);
  const BatchSolution best = SolveCondensed(d);
  INFO("J* = " << best.cost << ", cond(H) = " << best.condition);
  REQUIRE(best.condition < 1e3);  // the premise of the control tolerances below
  const Matrix initial = RandomMatrix(rng, d.m, d.horizon);  // away from the optimum

  SolverOptions options;
  options.method = method;
  options.backend = backend;
  options.regularization.type = RegularizationType::kNone;  // mu = 0
  options.line_search.type = LineSearchType::kBacktracking;
  REQUIRE(options.line_search.alphas.front() == 1.0);  // alpha = 1 is tried first

  // (b) the controls after iteration 1.
  {
    SolverOptions one = options;
    one.max_iterations = 1;
    Solver solver(d.problem, one);
    const SolveSummary summary = solver.Solve(initial);
    REQUIRE(summary.history.size() == 2);
    CHECK(summary.history[1].accepted);
    CHECK(summary.history[1].alpha == 1.0);
    // The controls are as accurate as cond(H) eps |U*| < 1e-12 (cond(H) < 1e3, checked;
    // measured <= 6e-15); 1e-9 is the bound, and a wrong gain or a lost term is O(1).
    const double control_error = RelativeDifference(solver.trajectory().controls, best.controls);
    INFO("relative control error " << control_error);
    CHECK(control_error < 1e-9);
  }

  // (a), (c): the full solve.
  std::vector<double> costs;
  Solver solver(d.problem, options);
  const SolveSummary summary =
      solver.Solve(initial, [&](const IterationRecord& r) { costs.push_back(r.cost); });
  INFO(summary.Message());
  REQUIRE(costs.size() >= 2);
  // The initial cost includes the history terms: it is the literal J of the initial controls.
  CHECK(RelativeDifference(costs[0], DirectCost(d, initial)) < 1e-12);  // summation order only
  INFO("J after iteration 1 = " << costs[1]);
  // J is flat at U*: its error is the rounding of the sums (measured <= 1e-15); 1e-9 is the
  // issue's bound, and a lost history term or a suboptimal step moves J at O(1e-3) or more.
  CHECK(RelativeDifference(costs[1], best.cost) < 1e-9);
  // The prediction of the full step is exact on LQ: J_0 - J_1 = -(sum d^T Q_u + 1/2 d^T Q_uu d).
  CHECK(summary.history[1].actual_reduction ==
        Approx(summary.history[1].expected_reduction).epsilon(1e-9));  // rounding of J_0 - J_1
  CHECK(summary.status == SolverStatus::kConverged);
  CHECK(summary.iterations >= 2);  // iteration 1 changes J by far more than the tolerance
  CHECK(summary.iterations <= 3);
  CHECK(RelativeDifference(summary.final_cost, best.cost) < 1e-9);                // as for costs[1]
  CHECK(RelativeDifference(solver.trajectory().controls, best.controls) < 1e-9);  // as in (b)
}

}  // namespace
}  // namespace test
}  // namespace ddpd
