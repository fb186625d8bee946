// SPDX-License-Identifier: BSD-3-Clause
// Box-constrained Delayed DDP: the box QP of the control step against an exhaustive
// active-set solve, a box-constrained linear-quadratic delayed problem against an independent
// condensed QP, KKT at the solution from the backward pass's Q_u, the structured and dense
// backends agreeing with bounds active, and bounds that never bind reproducing the
// unconstrained iterates bit for bit.

#include <Eigen/Cholesky>
#include <catch2/catch.hpp>
#include <utility>

#include "ddpd/solver/box_control_step.hpp"
#include "ddpd/solver/solver.hpp"
#include "test_helpers.hpp"

namespace ddpd {
namespace test {
namespace {

ControlBounds Box(const Vector& lower, const Vector& upper) {
  ControlBounds b;
  b.lower = lower;
  b.upper = upper;
  return b;
}

// The box QP by enumeration: every assignment of each coordinate to lower, upper or free, the
// free block solved exactly; the feasible assignment with the smallest value is the optimum
// (the QP is strictly convex, so it is unique). 3^m solves: fine for m <= 4.
Vector EnumerateBoxQp(const Matrix& h, const Vector& q, const Vector& lo, const Vector& hi) {
  const int m = static_cast<int>(q.size());
  int total = 1;
  for (int c = 0; c < m; ++c) total *= 3;
  Vector best;
  double best_value = INFINITY;
  for (int code = 0; code < total; ++code) {
    Vector x = Vector::Zero(m);
    std::vector<int> free;
    bool finite = true;
    for (int c = 0, rest = code; c < m; ++c, rest /= 3) {
      if (rest % 3 == 0)
        free.push_back(c);
      else
        x[c] = rest % 3 == 1 ? lo[c] : hi[c];
      if (!std::isfinite(x[c])) finite = false;
    }
    if (!finite) continue;
    const int f = static_cast<int>(free.size());
    if (f > 0) {
      Matrix hf(f, f);
      Vector rhs(f);
      for (int a = 0; a < f; ++a) {
        rhs[a] = -q[free[a]];
        for (int c = 0; c < m; ++c)
          if (std::find(free.begin(), free.end(), c) == free.end()) rhs[a] -= h(free[a], c) * x[c];
        for (int b = 0; b < f; ++b) hf(a, b) = h(free[a], free[b]);
      }
      const Vector z = hf.llt().solve(rhs);
      for (int a = 0; a < f; ++a) x[free[a]] = z[a];
    }
    if (((x.array() < lo.array()) || (x.array() > hi.array())).any()) continue;
    const double value = 0.5 * x.dot(h * x) + q.dot(x);
    if (value < best_value) {
      best_value = value;
      best = x;
    }
  }
  return best;
}

TEST_CASE("box QP: projected Newton finds the enumerated optimum", "[box][qp]") {
  std::mt19937 rng(14);
  int clamped_cases = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const int m = 1 + trial % 4;
    const Matrix h = RandomSpd(rng, m, 0.05);
    const Vector q = RandomVector(rng, m, -3, 3);
    Vector lo = RandomVector(rng, m, -1.5, 0.0), hi = RandomVector(rng, m, 0.0, 1.5);
    if (trial % 7 == 0) lo[0] = -INFINITY;
    if (trial % 11 == 0) hi[m - 1] = INFINITY;
    if (trial % 13 == 1 && std::isfinite(lo[0])) hi[0] = lo[0];  // a fixed control
    const Vector expected = EnumerateBoxQp(h, q, lo, hi);
    INFO("lo = " << lo.transpose() << ", hi = " << hi.transpose());
    REQUIRE(expected.size() == m);
    BoxQpWorkspace ws(m);
    Vector x = RandomVector(rng, m, -2, 2);  // any warm start
    REQUIRE(SolveBoxQp(h, q, lo, hi, x, ws));
    INFO("trial " << trial << ", m = " << m << ", " << ws.iterations << " iterations");
    // Both are exact solves of the same face's system: rounding of an m <= 4 system with
    // eigenvalues >= 0.05 and |q| <= 3 stays below 1e-12.
    CHECK((x - expected).cwiseAbs().maxCoeff() < 1e-12);
    CHECK(((x.array() >= lo.array()) && (x.array() <= hi.array())).all());  // inside, exactly
    if (ws.num_free < m) ++clamped_cases;
  }
  CHECK(clamped_cases > 50);  // the cases exercise the bounds
}

// -------------------------------------------------------------------------------------------
// A box-constrained LQ delayed problem against the condensed QP solved here.

struct Condensed {
  Matrix H;  // J(U) = 1/2 U^T H U + g^T U + constant, U = vec(controls)
  Vector g;
  double constant = 0;
};

Condensed Condense(const LinearQuadraticData& d) {
  const int n = d.n, m = d.m, N = d.horizon, k = d.k, size = m * N;
  const int last = d.window == CostWindow::kHistory ? k : 0;
  const Matrix h = SimulateLinear(d, Matrix::Zero(m, N));
  std::vector<Matrix> G(N + 1 + k, Matrix::Zero(n, size));
  for (int c = 0; c < size; ++c) {
    Matrix unit = Matrix::Zero(m, N);
    unit(c % m, c / m) = 1.0;
    const Matrix x = SimulateLinear(d, unit);
    for (int t = 1; t <= N; ++t) G[t + k].col(c) = x.col(t + k) - h.col(t + k);
  }
  Condensed q;
  q.H = Matrix::Zero(size, size);
  q.g = Vector::Zero(size);
  for (int t = -k; t <= N; ++t) {
    Matrix W = Matrix::Zero(n, n);
    for (int i = std::max(0, t); i <= std::min(N - 1, t + last); ++i) W += d.state_weight;
    if (t >= N - last) W += d.terminal_weight;
    const Vector e = h.col(t + k) - d.target;
    q.H += G[t + k].transpose() * W * G[t + k];
    q.g += G[t + k].transpose() * (W * e);
    q.constant += 0.5 * e.dot(W * e);
  }
  for (int i = 0; i < N; ++i) q.H.block(i * m, i * m, m, m) += d.control_weight;
  q.H = 0.5 * (q.H + q.H.transpose());
  return q;
}

// The box QP on U by projected Gauss-Seidel (cyclic exact coordinate minimisation with
// clipping, which converges for any positive definite H), then polished: the free set of the
// coordinate-descent point is solved exactly with an LDLT and the result checked for KKT.
Vector SolveCondensedBox(const Condensed& c, const Vector& lo, const Vector& hi) {
  const Eigen::Index size = c.g.size();
  Vector U = Vector::Zero(size);
  // Until a sweep moves nothing by more than 1e-13: the polish below makes the point exact and
  // the KKT checks after it would catch a wrong free set (20,000 fixed sweeps took 45 s under
  // the sanitizers).
  for (int sweep = 0; sweep < 20000; ++sweep) {
    double moved = 0;
    for (Eigen::Index r = 0; r < size; ++r) {
      const double rest = c.g[r] + c.H.row(r).dot(U) - c.H(r, r) * U[r];
      const double next = std::min(std::max(-rest / c.H(r, r), lo[r]), hi[r]);
      moved = std::max(moved, std::abs(next - U[r]));
      U[r] = next;
    }
    if (moved <= 1e-13) break;
  }
  std::vector<Eigen::Index> free;
  for (Eigen::Index r = 0; r < size; ++r)
    if (U[r] != lo[r] && U[r] != hi[r]) free.push_back(r);
  const Eigen::Index f = static_cast<Eigen::Index>(free.size());
  Matrix hf(f, f);
  Vector rhs(f);
  for (Eigen::Index a = 0; a < f; ++a) {
    rhs[a] = -c.g[free[a]];
    for (Eigen::Index r = 0; r < size; ++r)
      if (std::find(free.begin(), free.end(), r) == free.end()) rhs[a] -= c.H(free[a], r) * U[r];
    for (Eigen::Index b = 0; b < f; ++b) hf(a, b) = c.H(free[a], free[b]);
  }
  const Vector z = hf.ldlt().solve(rhs);
  for (Eigen::Index a = 0; a < f; ++a) U[free[a]] = z[a];
  const Vector gradient = c.H * U + c.g;
  for (Eigen::Index r = 0; r < size; ++r) {  // the polished point is the QP's KKT point
    REQUIRE(U[r] >= lo[r]);
    REQUIRE(U[r] <= hi[r]);
    if (U[r] == lo[r])
      REQUIRE(gradient[r] > -1e-12);
    else if (U[r] == hi[r])
      REQUIRE(gradient[r] < 1e-12);
    else
      REQUIRE(std::abs(gradient[r]) < 1e-12);
  }
  return U;
}

struct BoxLqCase {
  int k;
  CostWindow window;
  std::vector<int> zero_lags;
};

TEST_CASE("box-constrained LQ delayed problem: the condensed QP's solution", "[box][lq]") {
  const BoxLqCase lq =
      GENERATE(BoxLqCase{0, CostWindow::kHistory, {}}, BoxLqCase{2, CostWindow::kHistory, {}},
               BoxLqCase{3, CostWindow::kCurrent, {1}});
  const Backend backend = GENERATE(Backend::kStructured, Backend::kDense);
  const Method method = GENERATE(Method::kDdp, Method::kIlqr);
  std::mt19937 rng(1400 + lq.k);
  LinearQuadraticData d = MakeLinearQuadratic(rng, 3, 2, lq.k, 15, lq.window, lq.zero_lags);
  const Condensed c = Condense(d);
  const Vector free_optimum = c.H.ldlt().solve(-c.g);
  // Bounds at 40% of each control's largest unconstrained value (asymmetric), so that several
  // steps clamp.
  const Eigen::Map<const Matrix> u_free(free_optimum.data(), d.m, d.horizon);
  Vector lower(d.m), upper(d.m);
  for (int j = 0; j < d.m; ++j) {
    lower[j] = 0.4 * u_free.row(j).minCoeff();
    upper[j] = 0.5 * u_free.row(j).maxCoeff();
  }
  d.problem.control_bounds = Box(lower, upper);
  const Vector lo = lower.replicate(d.horizon, 1), hi = upper.replicate(d.horizon, 1);
  const Vector best = SolveCondensedBox(c, lo, hi);
  const double best_cost = 0.5 * best.dot(c.H * best) + c.g.dot(best) + c.constant;
  const Eigen::Map<const Matrix> u_best(best.data(), d.m, d.horizon);
  int clamped = 0;
  for (Eigen::Index r = 0; r < best.size(); ++r) clamped += best[r] == lo[r] || best[r] == hi[r];
  INFO("J* = " << best_cost << ", " << clamped << " clamped, backend " << ToString(backend)
               << ", method " << ToString(method) << ", k = " << lq.k);
  REQUIRE(clamped >= 4);

  SolverOptions options;
  options.backend = backend;
  options.method = method;
  options.regularization.type = RegularizationType::kNone;  // convex: Q_uu stays positive definite
  options.step_tolerance = 1e-14;
  options.cost_tolerance = 0;
  options.max_iterations = 50;
  Solver solver(d.problem, options);
  const SolveSummary summary = solver.Solve(Matrix::Zero(d.m, d.horizon));
  INFO(summary.Message() << ", J = " << summary.final_cost);
  CHECK(summary.status == SolverStatus::kConverged);
  // Two exact solves of the same QP (condition of H ~1e2): J and U agree to rounding, ~1e-13.
  CHECK(RelativeDifference(summary.final_cost, best_cost) < 1e-9);
  CHECK((solver.trajectory().controls - u_best).cwiseAbs().maxCoeff() < 1e-9);
  CHECK(summary.active_bounds == clamped);
  // Every control inside the box exactly.
  const Matrix& u = solver.trajectory().controls;
  CHECK((u.array() >= lower.replicate(1, d.horizon).array()).all());
  CHECK((u.array() <= upper.replicate(1, d.horizon).array()).all());

  // KKT from the final backward pass: Q_u at d = 0 is dJ/du (the adjoint), which the condensed
  // gradient H U + g gives independently; free controls have zero reduced gradient, clamped ones
  // a multiplier pushing out of the box.
  const Vector gradient = c.H * best + c.g;
  const Eigen::Map<const Matrix> g_best(gradient.data(), d.m, d.horizon);
  const Matrix& q_u = solver.policy().control_gradient;
  CHECK((q_u - g_best).cwiseAbs().maxCoeff() < 1e-9);  // the same gradient by two routes
  for (int i = 0; i < d.horizon; ++i)
    for (int j = 0; j < d.m; ++j) {
      INFO("step " << i << ", control " << j + 1 << ": u = " << u(j, i) << ", Q_u = " << q_u(j, i));
      if (u(j, i) == lower[j])
        CHECK(q_u(j, i) > -1e-10);
      else if (u(j, i) == upper[j])
        CHECK(q_u(j, i) < 1e-10);
      else
        CHECK(std::abs(q_u(j, i)) < 1e-10);
    }
  CHECK(summary.kkt_residual < 1e-10);
  // The gains of the clamped controls are zero in every delay block.
  for (int i = 0; i < d.horizon; ++i)
    for (int j = 0; j < d.m; ++j)
      if (u(j, i) == lower[j] || u(j, i) == upper[j])
        CHECK(solver.policy().gains[i].row(j).cwiseAbs().maxCoeff() == 0.0);
}

// -------------------------------------------------------------------------------------------
// Bounds that never bind; backends with bounds active.

struct Run {
  std::vector<IterationRecord> records;
  SolveSummary summary;
  Matrix controls, states;
  Policy policy;
};

Run SolveWith(const Problem& problem, SolverOptions options, Backend backend,
              const Matrix& initial_controls) {
  options.backend = backend;
  Solver solver(problem, options);
  Run run;
  run.summary =
      solver.Solve(initial_controls, [&](const IterationRecord& r) { run.records.push_back(r); });
  run.controls = solver.trajectory().controls;
  run.states = solver.trajectory().states;
  run.policy = solver.policy();
  return run;
}

Run SolveWith(const Problem& problem, SolverOptions options, Backend backend) {
  return SolveWith(problem, options, backend, Matrix::Zero(problem.control_dim(), problem.horizon));
}

// Gain rows that are exactly zero in every delay block: the controls the box QP clamped.
int ZeroGainRows(const Policy& policy) {
  int count = 0;
  for (const Matrix& gain : policy.gains)
    for (Eigen::Index r = 0; r < gain.rows(); ++r) count += gain.row(r).cwiseAbs().maxCoeff() == 0;
  return count;
}

TEST_CASE("bounds that never bind reproduce the unconstrained iterates bit for bit", "[box]") {
  const Backend backend = GENERATE(Backend::kStructured, Backend::kDense);
  const Method method = GENERATE(Method::kDdp, Method::kIlqr);
  Problem problem = MakeCstrProblem(10);
  SolverOptions options;
  options.method = method;
  // The dense reference: 8 iterations (3 under the sanitizers, where 8 took 40 s).
  options.max_iterations = backend == Backend::kDense ? (kUnderSanitizers ? 3 : 8) : 100;
  const Run free = SolveWith(problem, options, backend);
  problem.control_bounds = Box(Vector::Constant(2, -50.0), Vector::Constant(2, 50.0));
  const Run boxed = SolveWith(problem, options, backend);
  REQUIRE(free.records.size() == boxed.records.size());
  for (size_t it = 0; it < free.records.size(); ++it) {
    CHECK(free.records[it].cost == boxed.records[it].cost);
    CHECK(free.records[it].expected_reduction == boxed.records[it].expected_reduction);
    CHECK(free.records[it].mu == boxed.records[it].mu);
  }
  CHECK(free.controls == boxed.controls);
  CHECK(free.states == boxed.states);
  CHECK(free.policy.feedforward == boxed.policy.feedforward);
  for (size_t i = 0; i < free.policy.gains.size(); ++i)
    CHECK(free.policy.gains[i] == boxed.policy.gains[i]);
  CHECK(boxed.summary.active_bounds == 0);
}

// The two boxes on the paper CSTR: 0 is |u| <= 0.5, 1 is [-0.2, -1] ... [1, 0.25].
std::pair<Vector, Vector> PaperBox(int box) {
  Vector lower(2), upper(2);
  if (box == 0) {
    lower << -0.5, -0.5;
    upper << 0.5, 0.5;
  } else {
    lower << -0.2, -1.0;
    upper << 1.0, 0.25;
  }
  return {lower, upper};
}

TEST_CASE("paper CSTR with bounds active: structured and dense give the same iterates",
          "[box][backends][cstr]") {
  const Method method = GENERATE(Method::kDdp, Method::kIlqr);
  const int box = GENERATE(0, 1);
  Problem problem = MakeCstrProblem(10);
  const auto [lower, upper] = PaperBox(box);
  problem.control_bounds = Box(lower, upper);
  SolverOptions options;
  options.method = method;
  // From the unconstrained solution (u1 reaches -1.06), clipped into the box: the bounds bind
  // from the first backward pass on.
  const Problem free_problem = MakeCstrProblem(10);
  const Matrix start = SolveWith(free_problem, options, Backend::kStructured).controls;
  // The first iterations: the backends' rounding differences grow on the unstable plant
  // (measured after 5 iterations: 3e-9 in d with FMA, -march=native; after 3: below 1e-9).
  options.max_iterations = 3;
  const Run s = SolveWith(problem, options, Backend::kStructured, start);
  const Run d = SolveWith(problem, options, Backend::kDense, start);
  INFO("box " << box << ", method " << ToString(method));
  REQUIRE(s.records.size() == d.records.size());
  REQUIRE(s.records.size() >= 3);
  // As in test_backends_agree.cpp: two summation orders on an unstable plant (measured here
  // <= 1e-14 in J); a missing term would show at 1e-3.
  for (size_t it = 0; it < s.records.size(); ++it) {
    INFO("iteration " << it);
    CHECK(RelativeDifference(s.records[it].cost, d.records[it].cost) < 1e-9);
    CHECK(RelativeDifference(s.records[it].expected_reduction, d.records[it].expected_reduction) <
          1e-9);
    CHECK(s.records[it].alpha == d.records[it].alpha);
    CHECK(s.records[it].mu == d.records[it].mu);
  }
  // Controls of O(1) and steps of O(0.1) compared on the controls' scale.
  CHECK((s.controls - d.controls).cwiseAbs().maxCoeff() < 1e-9);
  // Steps of O(1) here (Gauss-Newton fallback passes included): on the scale 1 + max |d|.
  const double step_scale = 1 + s.policy.feedforward.cwiseAbs().maxCoeff();
  CHECK((s.policy.feedforward - d.policy.feedforward).cwiseAbs().maxCoeff() < 1e-9 * step_scale);
  for (size_t i = 0; i < s.policy.gains.size(); ++i)
    CHECK(RelativeDifference(s.policy.gains[i], d.policy.gains[i]) < 1e-9);
  // A control at a bound in one backend is at most rounding away from it in the other (the
  // clamped forward pass puts it exactly there when its unclamped value crosses by 1e-12).
  for (Eigen::Index i = 0; i < s.controls.cols(); ++i)
    for (Eigen::Index c = 0; c < 2; ++c) {
      const bool s_at = s.controls(c, i) == lower[c] || s.controls(c, i) == upper[c];
      const bool d_at = d.controls(c, i) == lower[c] || d.controls(c, i) == upper[c];
      if (s_at == d_at) continue;
      const double gap =
          std::min(std::abs(s.controls(c, i) - lower[c]) + std::abs(d.controls(c, i) - lower[c]),
                   std::abs(s.controls(c, i) - upper[c]) + std::abs(d.controls(c, i) - upper[c]));
      INFO("step " << i << ", control " << c);
      CHECK(gap < 1e-9);
    }
  CHECK(s.summary.active_bounds >= 5);  // the bounds bind at several steps
  CHECK(ZeroGainRows(s.policy) == ZeroGainRows(d.policy));
  CHECK(ZeroGainRows(s.policy) >= 2);  // and the QP clamps there (measured: 3 or more)
}

TEST_CASE("paper CSTR with bounds converges from zeros to a KKT point (default settings)",
          "[box][cstr]") {
  const int box = GENERATE(0, 1);
  Problem problem = MakeCstrProblem(10);
  const auto [lower, upper] = PaperBox(box);
  problem.control_bounds = Box(lower, upper);
  const Run run = SolveWith(problem, SolverOptions(), Backend::kStructured);
  INFO("box " << box);
  CHECK(run.summary.status == SolverStatus::kConverged);
  // kkt_residual is now the exact projected gradient over 1 + |J| (summary.hpp), not the
  // backward pass's Q_u (which gave 8e-11 and 4e-11): measured 8.9e-5 (|u| <= 0.5) and 2.8e-8.
  // J curves by ~1e11 along the gradient here (docs/algorithm.md, "Stopping rules"), so the
  // rule is the stationarity tolerance that converged requires.
  CHECK(run.summary.kkt_residual == run.summary.stationarity);
  CHECK(run.summary.stationarity <= SolverOptions().stationarity_tolerance);
  CHECK(run.summary.active_bounds >= 3);       // measured 3 and 37
  CHECK(run.summary.gauss_newton_passes > 0);  // the fallback is what gets it there
  // With the fallback off the same solve creeps (mu ~ 1e5, J still ~ 100 after 100 iterations).
  SolverOptions never;
  never.regularization.gauss_newton_fallback = GaussNewtonFallback::kNever;
  never.max_iterations = 40;
  const Run creeping = SolveWith(problem, never, Backend::kStructured);
  CHECK(creeping.summary.status == SolverStatus::kIterationLimit);
  CHECK(creeping.summary.final_cost > 2 * run.summary.final_cost);
}

TEST_CASE("initial controls outside the box are clipped", "[box]") {
  Problem problem = MakeCstrProblem(2, 20);
  problem.control_bounds = Box(Vector::Constant(2, -0.5), Vector::Constant(2, 0.5));
  SolverOptions options;
  options.max_iterations = 0;
  Solver solver(problem, options);
  Matrix u0 = Matrix::Zero(2, 20);
  u0(0, 3) = 2.0;
  u0(1, 7) = -0.7;
  u0(1, 8) = 0.5;  // at the bound: not moved
  const SolveSummary summary = solver.Solve(u0);
  CHECK(summary.clipped_initial_controls == 2);
  CHECK(solver.trajectory().controls(0, 3) == 0.5);
  CHECK(solver.trajectory().controls(1, 7) == -0.5);
  CHECK(summary.active_bounds == 3);
}

TEST_CASE("a problem with inconsistent bounds is rejected", "[box]") {
  Problem problem = MakeCstrProblem(2, 20);
  problem.control_bounds = Box(Vector::Constant(1, -0.5), Vector::Constant(1, 0.5));
  CHECK_THROWS_AS(Solver(problem, SolverOptions()), std::invalid_argument);
  problem.control_bounds = Box(Vector::Constant(2, 0.5), Vector::Constant(2, -0.5));
  CHECK_THROWS_AS(Solver(problem, SolverOptions()), std::invalid_argument);
  problem.control_bounds = Box(Vector::Constant(2, NAN), Vector::Constant(2, 0.5));
  CHECK_THROWS_AS(Solver(problem, SolverOptions()), std::invalid_argument);
}

}  // namespace
}  // namespace test
}  // namespace ddpd
