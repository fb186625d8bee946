// SPDX-License-Identifier: BSD-3-Clause
// The control step seam (solver/control_step.hpp): both backward passes take their d, K from a
// ControlStep, and the structured pass drops the K^T M term of the value update only when the
// step says its gain rows are exact (zero, or solving their row of Q~_uu K = -Q~_uw) and mu = 0.
// The dense reference always keeps the term, so the two agree only if the contract holds: a
// clamping step (as the box-constrained QP of the next issue) qualifies, damped gains do not.

#include <Eigen/Cholesky>
#include <catch2/catch.hpp>

#include "ddpd/solver/backward_pass.hpp"
#include "ddpd/solver/control_step.hpp"
#include "test_helpers.hpp"

namespace ddpd {
namespace test {
namespace {

// A stand-in for a box QP's step with control 0 clamped: d_0 = 0 and a zero gain row for it;
// the free controls use the exact factor of the free block (Tassa 2014's projected Newton at a
// fixed active set): its gain rows are exact. damping scales the free gains (damping != 1 makes
// them inexact); claim is what it reports. It allocates (a test double, not a hot-loop step).
class ClampFirstControl final : public ControlStep {
 public:
  ClampFirstControl(double damping, bool claim) : damping_(damping), claim_(claim) {}
  ControlStepResult Compute(const Matrix& q_uu_reg, const Vector& q_u, const Matrix& q_wu_reg,
                            Vector& d, MatrixRef gains_t) override {
    const Eigen::Index m = q_u.size();
    const Matrix free_block = q_uu_reg.bottomRightCorner(m - 1, m - 1);
    Eigen::LLT<Matrix> llt(free_block);
    if (llt.info() != Eigen::Success) return {};
    d(0) = 0;
    d.tail(m - 1) = -llt.solve(q_u.tail(m - 1));
    gains_t.col(0).setZero();
    gains_t.rightCols(m - 1) =
        -damping_ * llt.solve(q_wu_reg.rightCols(m - 1).transpose()).transpose();
    return {true, claim_};
  }

 private:
  double damping_;
  bool claim_;
};

// Passes a fixed answer on to the default step, to check the flag alone.
class ReportingStep final : public ControlStep {
 public:
  ReportingStep(std::unique_ptr<ControlStep> inner, bool full)
      : inner_(std::move(inner)), full_(full) {}
  ControlStepResult Compute(const Matrix& q_uu_reg, const Vector& q_u, const Matrix& q_wu_reg,
                            Vector& d, MatrixRef gains_t) override {
    ControlStepResult r = inner_->Compute(q_uu_reg, q_u, q_wu_reg, d, gains_t);
    r.gain_rows_exact = r.defined && full_;
    return r;
  }

 private:
  std::unique_ptr<ControlStep> inner_;
  bool full_;
};

struct Pass {
  Policy policy;
  ExpectedReduction expected;
  bool ok = false;
};

Pass Compute(const Problem& problem, const Trajectory& nominal, std::unique_ptr<BackwardPass> pass,
             const BackwardPassSettings& settings) {
  Pass p;
  p.policy = Policy(problem);
  p.ok = pass->ComputePolicy(nominal, JacobiansAlong(problem, nominal), settings, p.policy,
                             p.expected);
  return p;
}

double WorstGainDifference(const Policy& a, const Policy& b) {
  double worst = 0;
  for (size_t i = 0; i < a.gains.size(); ++i) {
    const double e = RelativeDifference(a.gains[i], b.gains[i]);
    if (!(e <= worst)) worst = e;  // a NaN wins, so it cannot pass as agreement
  }
  return worst;
}

// A nominal away from the optimum, where the value Hessian matters to the gains.
Trajectory Nominal(const Problem& problem) {
  Matrix u = Matrix::Zero(problem.control_dim(), problem.horizon);
  for (int i = 0; i < problem.horizon; ++i) u.col(i) << 0.2 * std::sin(0.1 * i), -0.1;
  return RolloutControls(problem, u);
}

// Problems on which the passes are defined at mu = 0 (full DDP on the unstable CSTR is not:
// docs/algorithm.md): iLQR on the CSTR, and full DDP on a linear-quadratic problem (k = 3, an
// inactive lag, the history window).
struct Case {
  const char* name;
  Problem problem;
  Method method;
};

std::vector<Case> Cases() {
  std::mt19937 rng(21);
  return {{"CSTR k = 5, ilqr", MakeCstrProblem(5, 40), Method::kIlqr},
          {"linear n = 3, m = 2, k = 3, ddp",
           MakeLinearQuadratic(rng, 3, 2, 3, 30, CostWindow::kHistory, {1}).problem, Method::kDdp}};
}

TEST_CASE("the two unconstrained steps agree, and both report that they solve the whole system",
          "[control_step]") {
  std::mt19937 rng(3);
  const int m = 3, s = 11;
  auto inverse = MakeInverseControlStep(m);
  auto llt = MakeLltControlStep(m, s);
  const Matrix q_uu = RandomSpd(rng, m, 0.5);
  const Vector q_u = RandomVector(rng, m);
  const Matrix q_wu = RandomMatrix(rng, s, m);
  Vector d1(m), d2(m);
  Matrix k1(s, m), k2(s, m);
  const ControlStepResult r1 = inverse->Compute(q_uu, q_u, q_wu, d1, k1);
  const ControlStepResult r2 = llt->Compute(q_uu, q_u, q_wu, d2, k2);
  CHECK((r1.defined && r1.gain_rows_exact));
  CHECK((r2.defined && r2.gain_rows_exact));
  // Q_uu d = -Q_u and Q_uu K = -Q_uw: residuals at rounding level (entries O(1), cond < 10).
  CHECK((q_uu * d1 + q_u).cwiseAbs().maxCoeff() < 1e-13);
  CHECK((q_uu * k1.transpose() + q_wu.transpose()).cwiseAbs().maxCoeff() < 1e-13);
  CHECK(RelativeDifference(d1, d2) < 1e-13);
  CHECK(RelativeDifference(k1, k2) < 1e-13);
  Matrix indefinite = q_uu;
  indefinite(0, 0) = -1;
  CHECK(!inverse->Compute(indefinite, q_u, q_wu, d1, k1).defined);
  CHECK(!llt->Compute(indefinite, q_u, q_wu, d2, k2).defined);
  Matrix not_finite = q_uu;
  not_finite(1, 1) = NAN;
  CHECK(!inverse->Compute(not_finite, q_u, q_wu, d1, k1).defined);
  CHECK(!llt->Compute(not_finite, q_u, q_wu, d2, k2).defined);
}

TEST_CASE("the structured pass honours the control step's exact-rows report",
          "[control_step][backends]") {
  for (const Case& c : Cases()) {
    INFO(c.name);
    const Problem& problem = c.problem;
    const Trajectory nominal = Nominal(problem);
    for (double mu : {0.0, 0.5}) {
      INFO("mu = " << mu);
      const BackwardPassSettings settings{c.method, RegularizationType::kState, mu};
      auto run = [&](bool structured, double damping, bool claim) {
        auto step = std::make_unique<ClampFirstControl>(damping, claim);
        return Compute(problem, nominal,
                       structured ? MakeStructuredBackwardPass(problem, std::move(step))
                                  : MakeDenseBackwardPass(problem, std::move(step)),
                       settings);
      };
      // The dense pass always uses the full value update: the reference for each step.
      const Pass dense_clamped = run(false, 1.0, true), dense_damped = run(false, 0.5, false);
      REQUIRE((dense_clamped.ok && dense_damped.ok));
      CHECK(dense_clamped.policy.feedforward.row(0).isZero());  // the clamped control has no step
      for (const Matrix& gain : dense_clamped.policy.gains) CHECK(gain.row(0).isZero());
      // Clamped rows zero, free rows exact: the structured pass may drop K^T M at mu = 0 (it
      // vanishes: zero rows of K meet M's clamped rows, M's free rows are zero) and must keep
      // it at mu > 0; either way it matches the dense pass (1e-9: test_backends_agree.cpp).
      const Pass clamped = run(true, 1.0, true);
      REQUIRE(clamped.ok);
      CHECK(RelativeDifference(clamped.policy.feedforward, dense_clamped.policy.feedforward) <
            1e-9);
      CHECK(WorstGainDifference(clamped.policy, dense_clamped.policy) < 1e-9);
      CHECK(RelativeDifference(clamped.expected.linear, dense_clamped.expected.linear) < 1e-9);
      // Damped gains reported as inexact: the full update, matching the dense pass.
      const Pass damped = run(true, 0.5, false);
      REQUIRE(damped.ok);
      CHECK(WorstGainDifference(damped.policy, dense_damped.policy) < 1e-9);
      CHECK(RelativeDifference(damped.expected.linear, dense_damped.expected.linear) < 1e-9);
      // The same damped gains wrongly reported as exact: at mu = 0 the pass drops a K^T M that
      // is not zero and the earlier steps' gains move far beyond rounding (the report is part
      // of the contract); at mu > 0 the pass keeps the full form whatever the step reports.
      const Pass lying = run(true, 0.5, true);
      REQUIRE(lying.ok);
      if (mu == 0) {
        CHECK(WorstGainDifference(lying.policy, dense_damped.policy) > 1e-6);
      } else {
        CHECK(WorstGainDifference(lying.policy, dense_damped.policy) < 1e-9);
      }
    }
  }
}

TEST_CASE("at mu = 0 the shortcut is exact up to rounding; the flag alone switches it",
          "[control_step]") {
  for (const Case& c : Cases()) {
    INFO(c.name);
    const Problem& problem = c.problem;
    const Trajectory nominal = Nominal(problem);
    const BackwardPassSettings settings{c.method, RegularizationType::kState, 0.0};
    const Pass shortcut = Compute(problem, nominal, MakeStructuredBackwardPass(problem), settings);
    const Pass full =
        Compute(problem, nominal,
                MakeStructuredBackwardPass(
                    problem, std::make_unique<ReportingStep>(MakeInverseControlStep(2), false)),
                settings);
    const Pass dense = Compute(problem, nominal, MakeDenseBackwardPass(problem), settings);
    REQUIRE((shortcut.ok && full.ok && dense.ok));
    // M = Q_uu K + Q_uw is zero up to rounding for unconstrained gains, so the two forms agree to
    // rounding (1e-9 as between backends), and both with the dense reference.
    CHECK(RelativeDifference(shortcut.policy.feedforward, full.policy.feedforward) < 1e-9);
    CHECK(WorstGainDifference(shortcut.policy, full.policy) < 1e-9);
    CHECK(WorstGainDifference(full.policy, dense.policy) < 1e-9);
    // The default step with the default flag is the solver's path: bit for bit the same as
    // passing the default step explicitly.
    const Pass explicit_default = Compute(
        problem, nominal, MakeStructuredBackwardPass(problem, MakeInverseControlStep(2)), settings);
    CHECK(explicit_default.policy.feedforward == shortcut.policy.feedforward);
    for (size_t i = 0; i < shortcut.policy.gains.size(); ++i)
      CHECK(explicit_default.policy.gains[i] == shortcut.policy.gains[i]);
  }
}

TEST_CASE("an undefined control step fails the pass", "[control_step]") {
  class Undefined final : public ControlStep {
   public:
    ControlStepResult Compute(const Matrix&, const Vector&, const Matrix&, Vector&,
                              MatrixRef) override {
      return {};
    }
  };
  const Problem problem = MakeCstrProblem(2, 10);
  const Trajectory nominal = Nominal(problem);
  const BackwardPassSettings settings;
  CHECK(!Compute(problem, nominal,
                 MakeStructuredBackwardPass(problem, std::make_unique<Undefined>()), settings)
             .ok);
  CHECK(!Compute(problem, nominal, MakeDenseBackwardPass(problem, std::make_unique<Undefined>()),
                 settings)
             .ok);
}

}  // namespace
}  // namespace test
}  // namespace ddpd
