// SPDX-License-Identifier: BSD-3-Clause
// Linear-quadratic delayed problems with linear constraints are convex QPs; their optimum is
// computed here independently of the library and compared with the augmented-Lagrangian solve:
//   x = G U + h (simulated from unit inputs),  J(U) = 1/2 U^T H U + q^T U + const,
//   constraints a_r^T U + b_r (<= 0 or == 0), one row per (step, constraint),
// solved by an active-set loop of dense KKT solves with Eigen,
//   [H  A_W^T] [U]   [-q  ]
//   [A_W   0 ] [l] = [-b_W],   W the working set (every equality, the active inequalities),
// adding the most violated inequality and dropping the most negative multiplier until neither
// exists. Then U, l satisfy the KKT conditions of a strictly convex QP (H positive definite,
// checked): l >= 0 on W's inequalities, every other row holds. That is its unique optimum and
// its multipliers (unique too where A_W has full row rank, checked).

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <Eigen/QR>
#include <catch2/catch.hpp>
#include <iomanip>
#include <random>
#include <sstream>

#include "constraint_builders.hpp"
#include "ddpd/solver/solver.hpp"
#include "lagrangian_certificate.hpp"
#include "test_helpers.hpp"

namespace ddpd {
namespace test {
namespace {

// A linear constraint sign * (x_t[state] - bound) at t = 1..N (path) or t = N (terminal).
struct LinearRow {
  int state;
  double bound, sign;
  bool terminal, equality;
};

struct Qp {
  Matrix H;
  Vector q;
  std::vector<Matrix> G;  // dx_t / dU, index t + k
  Matrix h;               // x at U = 0
  Matrix A;               // rows a_r^T
  Vector b;
  std::vector<bool> equality;
  std::vector<std::pair<int, int>> where;  // (step, constraint) of each row
};

Qp Condense(const LinearQuadraticData& d, const std::vector<LinearRow>& rows) {
  const int n = d.n, m = d.m, N = d.horizon, k = d.k, size = m * N;
  Qp qp;
  qp.h = SimulateLinear(d, Matrix::Zero(m, N));
  qp.G.assign(N + 1 + k, Matrix::Zero(n, size));
  for (int c = 0; c < size; ++c) {
    Matrix unit = Matrix::Zero(m, N);
    unit(c % m, c / m) = 1.0;
    const Matrix x = SimulateLinear(d, unit);
    for (int t = 1; t <= N; ++t) qp.G[t + k].col(c) = x.col(t + k) - qp.h.col(t + k);
  }
  REQUIRE(d.window == CostWindow::kHistory);
  qp.H = Matrix::Zero(size, size);
  qp.q = Vector::Zero(size);
  for (int t = 1; t <= N; ++t) {  // only states that move (the history is a constant of J)
    Matrix W = Matrix::Zero(n, n);
    for (int i = std::max(0, t); i <= std::min(N - 1, t + k); ++i) W += d.state_weight;
    if (t >= N - k) W += d.terminal_weight;
    qp.H += qp.G[t + k].transpose() * W * qp.G[t + k];
    qp.q += qp.G[t + k].transpose() * (W * (qp.h.col(t + k) - d.target));
  }
  for (int i = 0; i < N; ++i) qp.H.block(i * m, i * m, m, m) += d.control_weight;
  qp.H = 0.5 * (qp.H + qp.H.transpose());
  std::vector<Vector> a;
  for (int c = 0; c < static_cast<int>(rows.size()); ++c) {
    const LinearRow& r = rows[c];
    for (int t = r.terminal ? N : 1; t <= N; ++t) {
      a.push_back(r.sign * qp.G[t + k].row(r.state).transpose());
      qp.b.conservativeResize(qp.b.size() + 1);
      qp.b[qp.b.size() - 1] = r.sign * (qp.h(r.state, t + k) - r.bound);
      qp.equality.push_back(r.equality);
      qp.where.emplace_back(t, c);
    }
  }
  qp.A.resize(static_cast<Eigen::Index>(a.size()), size);
  for (size_t r = 0; r < a.size(); ++r) qp.A.row(static_cast<Eigen::Index>(r)) = a[r].transpose();
  return qp;
}

struct QpSolution {
  Vector U;
  Vector multiplier;  // per row of A, 0 off the working set
  int working = 0, loops = 0;
  double min_inequality_multiplier = INFINITY, max_inactive_value = -INFINITY;
  int rank_deficit = 0;  // of A_W
};

QpSolution SolveQp(const Qp& qp) {
  const Eigen::Index size = qp.H.rows(), rows = qp.A.rows();
  std::vector<bool> in(static_cast<size_t>(rows), false);
  for (Eigen::Index r = 0; r < rows; ++r) in[r] = qp.equality[r];
  QpSolution s;
  for (s.loops = 1; s.loops <= 200; ++s.loops) {
    std::vector<Eigen::Index> w;
    for (Eigen::Index r = 0; r < rows; ++r)
      if (in[r]) w.push_back(r);
    const Eigen::Index nw = static_cast<Eigen::Index>(w.size());
    Matrix K = Matrix::Zero(size + nw, size + nw);
    Vector rhs(size + nw);
    K.topLeftCorner(size, size) = qp.H;
    rhs.head(size) = -qp.q;
    for (Eigen::Index e = 0; e < nw; ++e) {
      K.block(size + e, 0, 1, size) = qp.A.row(w[e]);
      K.block(0, size + e, size, 1) = qp.A.row(w[e]).transpose();
      rhs[size + e] = -qp.b[w[e]];
    }
    const Vector z = K.fullPivLu().solve(rhs);
    s.U = z.head(size);
    s.multiplier = Vector::Zero(rows);
    for (Eigen::Index e = 0; e < nw; ++e) s.multiplier[w[e]] = z[size + e];
    // The most negative inequality multiplier leaves; else the most violated row enters.
    Eigen::Index leave = -1, enter = -1;
    double most_negative = -1e-12, most_violated = 1e-12;  // rounding of the KKT solve
    for (Eigen::Index r = 0; r < rows; ++r) {
      if (qp.equality[r]) continue;
      if (in[r] && s.multiplier[r] < most_negative) most_negative = s.multiplier[leave = r];
      const double value = qp.A.row(r).dot(s.U) + qp.b[r];
      if (!in[r] && value > most_violated) most_violated = value, enter = r;
    }
    if (leave >= 0) {
      in[leave] = false;
      continue;
    }
    if (enter >= 0) {
      in[enter] = true;
      continue;
    }
    s.working = static_cast<int>(nw);
    Matrix A_w(nw, size);
    for (Eigen::Index e = 0; e < nw; ++e) A_w.row(e) = qp.A.row(w[e]);
    s.rank_deficit = static_cast<int>(nw - Eigen::ColPivHouseholderQR<Matrix>(A_w).rank());
    for (Eigen::Index r = 0; r < rows; ++r) {
      if (qp.equality[r]) continue;
      if (in[r])
        s.min_inequality_multiplier = std::min(s.min_inequality_multiplier, s.multiplier[r]);
      else
        s.max_inactive_value = std::max(s.max_inactive_value, qp.A.row(r).dot(s.U) + qp.b[r]);
    }
    return s;
  }
  FAIL("the active-set loop did not settle in 200 rounds");
  return s;
}

// The LQ problem with rows as ExpressionConstraints (names x1..xn).
void AddConstraints(LinearQuadraticData& d, const std::vector<LinearRow>& rows) {
  for (const LinearRow& r : rows) {
    std::ostringstream text;
    text << std::setprecision(17) << "x" << r.state + 1 << " - (" << r.bound << ")";
    d.problem.constraints.push_back(ExpressionConstraint(
        d.problem, text.str(), r.terminal ? ConstraintSteps::kTerminal : ConstraintSteps::kStates,
        r.equality ? ConstraintType::kEquality : ConstraintType::kInequality, r.sign));
  }
}

// The table of the QP's multipliers (for the certificate of the reference itself).
ConstraintTable TableOf(const LinearQuadraticData& d, const Qp& qp, const QpSolution& s,
                        int constraints) {
  ConstraintTable t;
  t.value = Matrix::Zero(d.horizon + 1, constraints);
  t.multiplier = Matrix::Zero(d.horizon + 1, constraints);
  t.imposed.setConstant(d.horizon + 1, constraints, false);
  for (Eigen::Index r = 0; r < qp.A.rows(); ++r) {
    const auto [i, c] = qp.where[r];
    t.imposed(i, c) = true;
    t.value(i, c) = qp.A.row(r).dot(s.U) + qp.b[r];
    t.multiplier(i, c) = s.multiplier[r];
  }
  return t;
}

struct LqCase {
  const char* name;
  std::vector<LinearRow> rows;  // bounds: relative to the unconstrained optimum (see Bind)
};

// Places each path bound inside the range the unconstrained optimum's x[state] spans over
// 1..N (so it binds at some steps and not at others), a terminal equality away from its value.
std::vector<LinearRow> Bind(const LinearQuadraticData& d, const Qp& qp,
                            std::vector<LinearRow> rows) {
  const Vector U = qp.H.ldlt().solve(-qp.q);
  Matrix x = qp.h;
  for (int t = 1; t <= d.horizon; ++t) x.col(t + d.k) += qp.G[t + d.k] * U;
  for (LinearRow& r : rows) {
    const auto path = x.row(r.state).segment(1 + d.k, d.horizon);
    if (r.terminal)
      r.bound = x(r.state, d.horizon + d.k) + r.bound;
    else if (r.sign > 0)  // x <= bound: below the largest value
      r.bound = path.maxCoeff() - r.bound * (path.maxCoeff() - path.minCoeff());
    else  // x >= bound: above the smallest
      r.bound = path.minCoeff() + r.bound * (path.maxCoeff() - path.minCoeff());
  }
  return rows;
}

LinearQuadraticData MakeCase(const LqCase& c, std::vector<LinearRow>& rows, Qp& qp) {
  std::mt19937 rng(4242);
  LinearQuadraticData d = MakeLinearQuadratic(rng, 3, 2, 2, 15, CostWindow::kHistory);
  qp = Condense(d, {});
  rows = Bind(d, qp, c.rows);
  qp = Condense(d, rows);
  AddConstraints(d, rows);
  return d;
}

const LqCase kCases[] = {
    // x1 <= c at every step, c 60% of the way down from the free optimum's peak
    {"path x1 <= c", {{0, 0.6, 1.0, false, false}}},
    // x1(N) == its free value + 0.5
    {"terminal x1 == c", {{0, 0.5, 1.0, true, true}}},
    // both, and x2 >= c2 (a ">=" constraint: sign -1)
    {"path x1 <= c, x2 >= c2, terminal x3 == c3",
     {{0, 0.3, 1.0, false, false}, {1, 0.25, -1.0, false, false}, {2, -0.4, 1.0, true, true}}},
};

TEST_CASE("the QP reference satisfies its KKT conditions and the certificate",
          "[constraints][lq][reference]") {
  const int which = GENERATE(0, 1, 2);
  const LqCase& c = kCases[which];
  INFO(c.name);
  std::vector<LinearRow> rows;
  Qp qp;
  const LinearQuadraticData d = MakeCase(c, rows, qp);
  const Eigen::LDLT<Matrix> ldlt(qp.H);
  REQUIRE(ldlt.info() == Eigen::Success);
  REQUIRE(ldlt.vectorD().minCoeff() > 0);  // strictly convex: the KKT point is the optimum
  const QpSolution s = SolveQp(qp);
  INFO("working set " << s.working << " of " << qp.A.rows() << " rows, " << s.loops << " loops");
  CHECK(s.rank_deficit == 0);
  CHECK(s.working >= 1);
  if (which != 1) {
    CHECK(s.min_inequality_multiplier > 1e-6);  // strictly active: a clean working set
    CHECK(s.max_inactive_value < -1e-6);
    CHECK(s.working < qp.A.rows());  // binds at some steps, not all
  }
  // The certificate (the library's model and costs, the QP's multipliers) finds it stationary:
  // the same gradient by two routes, rounding-level apart (cond(H) ~ 1e2).
  const Matrix controls = Eigen::Map<const Matrix>(s.U.data(), d.m, d.horizon);
  const Trajectory traj = RolloutControls(d.problem, controls);
  const LagrangianCertificate cert =
      CertifyFirstOrder(d.problem, traj, TableOf(d, qp, s, static_cast<int>(rows.size())), 1e-6);
  INFO("stationarity " << cert.stationarity << ", violation " << cert.max_violation);
  CHECK(cert.stationarity < 1e-12);
  CHECK(cert.max_violation < 1e-12);
  CHECK(cert.value_mismatch < 1e-12);
}

TEST_CASE("augmented-Lagrangian DDP matches the exact QP solution of a constrained LQ problem",
          "[constraints][lq]") {
  const int which = GENERATE(0, 1, 2);
  const Backend backend = GENERATE(Backend::kStructured, Backend::kDense);
  const LqCase& c = kCases[which];
  INFO(c.name << ", backend " << ToString(backend));
  std::vector<LinearRow> rows;
  Qp qp;
  const LinearQuadraticData d = MakeCase(c, rows, qp);
  const QpSolution best = SolveQp(qp);
  const Matrix best_controls = Eigen::Map<const Matrix>(best.U.data(), d.m, d.horizon);

  SolverOptions options;
  options.backend = backend;
  Solver solver(d.problem, options);
  const SolveSummary summary = solver.Solve(Matrix::Zero(d.m, d.horizon));
  INFO(summary.Message() << ", outer iterations " << summary.outer_iterations << ", violation "
                         << summary.constraint_violation);
  CHECK(summary.status == SolverStatus::kConverged);
  CHECK(summary.constraint_violation <= options.constraints.tolerance);
  const ConstraintTable* table = solver.constraints();
  REQUIRE(table != nullptr);

  // The solve ends with every violation <= tolerance = 1e-6; a violation of e moves the
  // optimum by ~ |H^-1 A^T| e (cond(H) ~ 1e2, |U*| ~ 1) and the multipliers by the same over the
  // constraints' own conditioning. Measured (both backends alike): controls 7e-8, 1.4e-8, 8.1e-7
  // relative, multipliers 4.1e-7, 4.9e-8, 1.8e-5 absolute on scales 0.84, 2.1, 21 (the third case's
  // terminal equality). 1e-5 relative for both leaves a margin of 10 over the worst; a wrong
  // active set, a lost multiplier term or a wrong sign moves either by 1e-2 or more.
  const double control_error = RelativeDifference(solver.trajectory().controls, best_controls);
  double multiplier_error = 0, multiplier_scale = 0;
  for (Eigen::Index r = 0; r < qp.A.rows(); ++r) {
    const auto [i, k] = qp.where[r];
    multiplier_error =
        std::max(multiplier_error, std::abs(table->multiplier(i, k) - best.multiplier[r]));
    multiplier_scale = std::max(multiplier_scale, std::abs(best.multiplier[r]));
  }
  INFO("control error " << control_error << ", multiplier error " << multiplier_error << " (scale "
                        << multiplier_scale << ")");
  CHECK(control_error < 1e-5);
  CHECK(multiplier_error < 1e-5 * std::max(1.0, multiplier_scale));

  const LagrangianCertificate cert =
      CertifyFirstOrder(d.problem, solver.trajectory(), *table, options.constraints.tolerance);
  INFO("certificate: stationarity " << cert.stationarity << ", min active lambda "
                                    << cert.min_active_multiplier << ", max inactive |lambda| "
                                    << cert.max_inactive_multiplier);
  CHECK(cert.stationarity < 1e-6);
  CHECK(cert.max_violation <= options.constraints.tolerance);
  CHECK(cert.min_active_multiplier >= 0);
  CHECK(cert.max_inactive_multiplier == 0);
}

}  // namespace
}  // namespace test
}  // namespace ddpd
