// SPDX-License-Identifier: BSD-3-Clause
// The derivative checker (model/derivative_check.hpp): it passes correct models and costs, and it
// finds a planted error in each block it reports, naming the block.

#include <catch2/catch.hpp>

#include "ddpd/model/derivative_check.hpp"
#include "ddpd/models/quadratic_window_cost.hpp"
#include "ddpd/solver/rollout.hpp"
#include "test_helpers.hpp"

using namespace ddpd;

namespace {

// x_{i+1} = x_i + 0.1 sin(x_{i-1}) u (n = 1, m = 1, k = 1), with an optional planted error.
class ScalarDelayedModel final : public DelayedDynamics {
 public:
  enum class Bug { kNone, kJacobianState, kJacobianControl, kHessian };
  explicit ScalarDelayedModel(Bug bug) : bug_(bug) {}
  int state_dim() const override { return 1; }
  int control_dim() const override { return 1; }
  int num_delays() const override { return 1; }
  const std::vector<int>& active_blocks() const override { return active_; }
  void Next(const WindowView& w, ConstVectorRef u, VectorRef next, ModelScratch*) const override {
    next[0] = w.block(0)[0] + 0.1 * std::sin(w.block(1)[0]) * u[0];
  }
  void Jacobian(const WindowView& w, ConstVectorRef u, MatrixRef J, ModelScratch*) const override {
    const double x1 = w.block(1)[0];
    J(0, 0) = 1.0;
    J(0, 1) = 0.1 * std::cos(x1) * u[0] * (bug_ == Bug::kJacobianState ? 1.001 : 1.0);
    J(0, 2) = 0.1 * std::sin(x1) + (bug_ == Bug::kJacobianControl ? 1e-3 : 0.0);
  }
  void HessianContraction(const WindowView& w, ConstVectorRef u, ConstVectorRef lambda, MatrixRef H,
                          ModelScratch*) const override {
    const double x1 = w.block(1)[0];
    H.setZero();
    H(1, 1) = -0.1 * std::sin(x1) * u[0] * lambda[0];
    H(1, 2) = H(2, 1) = 0.1 * std::cos(x1) * lambda[0] * (bug_ == Bug::kHessian ? 0.99 : 1.0);
  }

 private:
  Bug bug_;
  std::vector<int> active_{0, 1};
};

DerivativeCheckReport Check(ScalarDelayedModel::Bug bug) {
  Problem problem;
  problem.dynamics = std::make_shared<ScalarDelayedModel>(bug);
  problem.stage_cost =
      std::make_shared<QuadraticWindowCost>(Matrix::Identity(1, 1), 0.1 * Matrix::Identity(1, 1),
                                            Vector::Zero(1), CostWindow::kHistory, 1);
  problem.terminal_cost = std::make_shared<QuadraticWindowCost>(
      Matrix::Identity(1, 1), Matrix(0, 0), Vector::Zero(1), CostWindow::kHistory, 1);
  problem.horizon = 20;
  problem.time_step = 0.1;
  problem.initial_history = Matrix::Constant(1, 2, 0.7);
  Trajectory rollout(problem);
  rollout.controls.setConstant(0.5);
  RolloutWorkspace ws(problem);
  REQUIRE(RolloutOpenLoop(problem, rollout, ws));
  return CheckDerivatives(problem, rollout.states, rollout.controls);
}

double ErrorOf(const DerivativeCheckReport& report, const std::string& block) {
  for (const auto& b : report.blocks)
    if (b.block == block) return b.error;
  FAIL("no block " << block);
  return 0;
}

}  // namespace

TEST_CASE("the derivative checker passes a correct model and cost and reports every block") {
  const DerivativeCheckReport report = Check(ScalarDelayedModel::Bug::kNone);
  CHECK(report.passed());
  for (const char* block : {"f_x[j=0]", "f_x[j=1]", "f_u", "lambda.f_zz", "L_x", "L_xx", "L_u",
                            "L_ux", "L_uu", "L_N,x", "L_N,xx"})
    CHECK(ErrorOf(report, block) < 1e-8);  // central differences of O(1) smooth terms: ~1e-10
}

TEST_CASE("the derivative checker finds a planted error in the block it is in") {
  using Bug = ScalarDelayedModel::Bug;
  // Each planted error is O(1e-3) of its entry, far above the 1e-6 tolerance; the cost blocks stay
  // within it (a wrong Jacobian also shows in lambda.f_zz, whose differences are taken of it).
  for (auto [bug, block] : {std::pair<Bug, const char*>{Bug::kJacobianState, "f_x[j=1]"},
                            {Bug::kJacobianControl, "f_u"},
                            {Bug::kHessian, "lambda.f_zz"}}) {
    const DerivativeCheckReport report = Check(bug);
    INFO(block);
    CHECK(!report.passed());
    CHECK(ErrorOf(report, block) > 1e-5);
    for (const auto& b : report.blocks)
      if (b.block.rfind("L_", 0) == 0) CHECK(b.error < 1e-6);
    if (bug == Bug::kHessian) CHECK(ErrorOf(report, "f_x[j=1]") < 1e-6);
  }
}
