// SPDX-License-Identifier: BSD-3-Clause
// The backward pass's prediction of the forward pass, checked against the forward pass itself.
// Along the closed-loop rollout J(alpha) = J(RolloutClosedLoop(nominal, policy, alpha)):
//   dJ/dalpha (0) = expected.linear = sum_i d_i^T Q_u,i               (mu = 0, any model)
//   J''(0) / 2 = quadratic                                              (DDP, mu = 0)
//   J(alpha) - J(0) = alpha linear + alpha^2 quadratic, exactly        (LQ, mu = 0)
// with ExpectedReduction::At(alpha) = -(alpha linear + alpha^2 quadratic) = J(0) - J(alpha).
// (With mu > 0 the value update is Tassa's eq. 11 expansion about the regularised step, so the
// first identity holds only to O(mu); these tests run the passes with mu = 0.)

#include <catch2/catch.hpp>

#include "test_helpers.hpp"

namespace ddpd {
namespace test {
namespace {

struct Pass {
  Policy policy;
  ExpectedReduction expected;
  bool ok = false;
};

Pass RunBackward(const Problem& problem, const Trajectory& nominal, Backend backend,
                 Method method) {
  auto pass = backend == Backend::kStructured ? MakeStructuredBackwardPass(problem)
                                              : MakeDenseBackwardPass(problem);
  Pass out;
  out.policy = Policy(problem);
  const BackwardPassSettings settings{method, RegularizationType::kNone, 0.0};
  out.ok = pass->ComputePolicy(nominal, JacobiansAlong(problem, nominal), settings, out.policy,
                               out.expected);
  return out;
}

// J of the closed-loop rollout of policy around nominal with step alpha (NaN if not finite).
double ClosedLoopCost(const Problem& problem, const Trajectory& nominal, const Policy& policy,
                      double alpha) {
  Trajectory candidate(problem);
  RolloutWorkspace ws(problem);
  if (!RolloutClosedLoop(problem, nominal, policy, alpha, candidate, ws)) return NAN;
  return candidate.cost;
}

struct CstrCase {
  int k;
  CostWindow window;
  Method method;
  int horizon;
  double control_scale;  // initial controls: control_scale * uniform(-1, 1)
};

TEST_CASE("first-order prediction equals dJ/dalpha of the closed-loop rollout on the CSTR",
          "[expected][cstr]") {
  // Full DDP needs Q_uu > 0 at mu = 0, which on the unstable CSTR holds over short horizons
  // (N = 20 from the paper's u = 0; at N = 100 the V'_0 . f_xx terms make it indefinite).
  // iLQR's Q_uu is positive definite anywhere, so it also runs the paper's N = 100 from random
  // controls, where the delayed block x_{i-k} matters at most steps.
  const CstrCase c = GENERATE(CstrCase{10, CostWindow::kHistory, Method::kDdp, 20, 0.0},
                              CstrCase{10, CostWindow::kCurrent, Method::kDdp, 20, 0.0},
                              CstrCase{2, CostWindow::kHistory, Method::kDdp, 20, 0.0},
                              CstrCase{0, CostWindow::kHistory, Method::kDdp, 20, 0.3},
                              CstrCase{10, CostWindow::kHistory, Method::kIlqr, 20, 0.0},
                              CstrCase{10, CostWindow::kHistory, Method::kIlqr, 100, 0.3},
                              CstrCase{2, CostWindow::kCurrent, Method::kIlqr, 100, 0.3},
                              CstrCase{0, CostWindow::kHistory, Method::kIlqr, 100, 0.3});
  const Backend backend = GENERATE(Backend::kStructured, Backend::kDense);
  INFO("k = " << c.k << ", " << (c.window == CostWindow::kHistory ? "history" : "current")
              << " window, method " << ToString(c.method) << ", N = " << c.horizon << ", backend "
              << ToString(backend));
  const Problem problem = MakeCstrProblem(c.k, c.horizon, 0.05, c.window);
  std::mt19937 rng(31 + c.k);
  const Trajectory nominal =
      RolloutControls(problem, c.control_scale * RandomMatrix(rng, 2, c.horizon));
  const Pass pass = RunBackward(problem, nominal, backend, c.method);
  REQUIRE(pass.ok);                   // Q_uu positive definite at mu = 0 along this nominal
  REQUIRE(pass.expected.linear < 0);  // a descent direction

  // At alpha = 0 the rollout reproduces the nominal, bit for bit.
  CHECK(ClosedLoopCost(problem, nominal, pass.policy, 0.0) == nominal.cost);

  // Central difference of J(alpha): error h^2/6 |J'''| + eps |J| / h. Measured at h = 1e-4
  // the error is <= 7e-7 |J'| and scales as h^2 (the unstable plant makes |J'''| ~ 400 |J'|),
  // so h = 1e-5 gives ~7e-9 truncation and ~1e-10 rounding (|J| <= 150, |J'| >= 0.6).
  const double h = 1e-5;
  const double jp = ClosedLoopCost(problem, nominal, pass.policy, h);
  const double jm = ClosedLoopCost(problem, nominal, pass.policy, -h);
  const double slope = (jp - jm) / (2 * h);
  INFO("expected.linear = " << pass.expected.linear << ", central difference " << slope);
  // 1e-7 relative: ~15x the worst measured error, far below any missing or misplaced Q_u term.
  CHECK(slope == Approx(pass.expected.linear).epsilon(1e-7));
}

TEST_CASE("DDP second-order prediction equals d2J/dalpha2 / 2 on the CSTR, iLQR does not",
          "[expected][cstr]") {
  // For DDP with mu = 0 the value expansion is the exact second-order expansion of the
  // closed-loop cost, so J(alpha) = J(0) + alpha linear + alpha^2 quadratic + O(alpha^3): this
  // checks every V'_0 . f_zz term (Q_jl, Q_ju, Q_uu). iLQR drops them, so its `quadratic` is
  // only the Gauss-Newton part; that it misses J''(0) / 2 shows the check has teeth.
  const CstrCase c = GENERATE(CstrCase{10, CostWindow::kHistory, Method::kDdp, 20, 0.0},
                              CstrCase{10, CostWindow::kCurrent, Method::kDdp, 20, 0.0},
                              CstrCase{2, CostWindow::kHistory, Method::kDdp, 20, 0.0},
                              CstrCase{0, CostWindow::kHistory, Method::kDdp, 20, 0.3});
  const Method method = GENERATE(Method::kDdp, Method::kIlqr);  // c.method: the nominal's
  const Backend backend = GENERATE(Backend::kStructured, Backend::kDense);
  INFO("k = " << c.k << ", " << (c.window == CostWindow::kHistory ? "history" : "current")
              << " window, method " << ToString(method) << ", backend " << ToString(backend));
  const Problem problem = MakeCstrProblem(c.k, c.horizon, 0.05, c.window);
  std::mt19937 rng(31 + c.k);
  const Trajectory nominal =
      RolloutControls(problem, c.control_scale * RandomMatrix(rng, 2, c.horizon));
  const Pass pass = RunBackward(problem, nominal, backend, method);
  REQUIRE(pass.ok);
  // Central second difference: error h^2/12 |J''''| + 4 eps |J| / h^2. Measured it scales as
  // h^2 and is <= 4.4e-3 relative at h = 1e-3, so at h = 1e-4 truncation is ~4e-5 and
  // rounding ~4 * 2e-16 * 4 / 1e-8 ~ 3e-7 against |J''| >= 0.6.
  const double h = 1e-4;
  const double curvature = (ClosedLoopCost(problem, nominal, pass.policy, h) - 2 * nominal.cost +
                            ClosedLoopCost(problem, nominal, pass.policy, -h)) /
                           (h * h);
  INFO("2 quadratic = " << 2 * pass.expected.quadratic << ", J''(0) = " << curvature);
  if (method == Method::kDdp) {
    // 5e-4 relative: 10x the worst measured error; a missing f_zz term moves it by >= 10%.
    CHECK(curvature == Approx(2 * pass.expected.quadratic).epsilon(5e-4));
  } else {
    // Measured misses: 12% to 37% on these cases; 1% is far outside the difference error.
    CHECK(std::abs(curvature / (2 * pass.expected.quadratic) - 1) > 1e-2);
  }
}

TEST_CASE("first- and second-order prediction are exact on a linear-quadratic problem",
          "[expected][lq]") {
  const int k = GENERATE(0, 1, 3);
  const CostWindow window = GENERATE(CostWindow::kHistory, CostWindow::kCurrent);
  const Backend backend = GENERATE(Backend::kStructured, Backend::kDense);
  INFO("k = " << k << ", " << (window == CostWindow::kHistory ? "history" : "current")
              << " window, backend " << ToString(backend));
  std::mt19937 rng(3000 + 10 * k + static_cast<int>(window));
  const LinearQuadraticData d = MakeLinearQuadratic(rng, 3, 2, k, 15, window);
  const Trajectory nominal = RolloutControls(d.problem, RandomMatrix(rng, d.m, d.horizon));
  const Pass pass = RunBackward(d.problem, nominal, backend, Method::kDdp);
  REQUIRE(pass.ok);
  REQUIRE(pass.expected.linear < 0);
  INFO("linear " << pass.expected.linear << ", quadratic " << pass.expected.quadratic);
  // With mu = 0, d = -Q_uu^{-1} Q_u, so d^T Q_u = -d^T Q_uu d step by step: the predicted
  // J(alpha) is minimal at alpha = 1. Rounding of two sums of 15 terms: 1e-12 relative.
  CHECK(pass.expected.linear == Approx(-2 * pass.expected.quadratic).epsilon(1e-12));

  // J(alpha) is exactly quadratic in alpha (states and controls are affine in alpha), so the
  // prediction must hold at any alpha, including negative and beyond the full step.
  for (double alpha : {-0.5, 0.1, 0.3, 1.0, 1.7}) {
    const double actual = nominal.cost - ClosedLoopCost(d.problem, nominal, pass.policy, alpha);
    INFO("alpha = " << alpha << ": actual " << actual << ", predicted " << pass.expected.At(alpha));
    // Both sides carry only rounding, ~eps |J| (measured <= 3e-15 relative): 1e-12 relative,
    // with an absolute floor of 1e-12 |J| in case a reduction is tiny.
    CHECK(actual == Approx(pass.expected.At(alpha)).epsilon(1e-12).margin(1e-12 * nominal.cost));
  }
}

}  // namespace
}  // namespace test
}  // namespace ddpd
