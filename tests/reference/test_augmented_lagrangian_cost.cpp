// SPDX-License-Identifier: BSD-3-Clause
// The augmented-Lagrangian cost (the inner problem of the constrained outer loop): every
// derivative block against central differences, with constraints of every kind reading lags
// and past controls, so the gradient outer products land in coupled blocks; and the penalty
// terms against their closed forms.

#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "cost_derivative_checks.hpp"
#include "ddpd/constraints/augmented_lagrangian_cost.hpp"
#include "ddpd/expr/expression_cost.hpp"
#include "ddpd/models/quadratic_window_cost.hpp"

namespace ddpd {
namespace test {
namespace {

constexpr int kN = 3, kM = 2, kK = 3, kHorizon = 8;
constexpr double kDt = 0.5;

struct Fixture {
  expr::CostSpec spec;
  std::vector<Constraint> constraints;
  std::shared_ptr<AugmentedMultipliers> multipliers = std::make_shared<AugmentedMultipliers>();

  Fixture() {
    spec.states = {"a", "b"};  // the window's third state carries the past control u_{i-1}
    spec.controls = {"u", "w"};
    spec.num_delays = kK;
    spec.dt = kDt;
    spec.control_history = {2, {0}, {1}};
  }
  void Add(const std::string& text, ConstraintType type, ConstraintSteps steps, double sign,
           SoftPenalty soft = SoftPenalty::kNone, double weight = 0) {
    Constraint c;
    c.name = text;
    c.type = type;
    c.steps = steps;
    c.sign = sign;
    c.soft = soft;
    c.soft_weight = weight;
    spec.expression = text;
    spec.terminal = false;
    if (steps != ConstraintSteps::kTerminal) {
      auto f = expr::CompileCost(spec);
      c.blocks = f->gradient_blocks();
      c.reads_controls = f->reads_controls();
      c.stage = f;
    }
    if (steps != ConstraintSteps::kControls) {
      spec.terminal = true;
      auto f = expr::CompileCost(spec);
      if (c.blocks.empty()) c.blocks = f->gradient_blocks();
      c.terminal = f;
    }
    constraints.push_back(std::move(c));
  }
  std::shared_ptr<const WindowCost> Base(bool terminal) {
    spec.terminal = terminal;
    spec.expression = terminal ? "a^2 + lag(b, 2)^2" : "a^2 + b^2 + 0.1*u^2 + 0.1*w^2";
    return expr::CompileCost(spec);
  }
  AugmentedLagrangianCost Cost(bool terminal) {
    return AugmentedLagrangianCost(Base(terminal), constraints, terminal, kN, kM, kK, kHorizon, kDt,
                                   multipliers);
  }
};

}  // namespace

TEST_CASE("Penalize: the proximal terms and their multiplier estimates", "[constraints]") {
  Constraint c;
  const double rho = 4, lambda = 0.5;
  SECTION("hard inequality, active and inactive") {
    PenaltyTerm t = Penalize(c, 0.25, lambda, rho);  // y = 1.5 > 0
    CHECK(t.value == Approx(lambda * 0.25 + rho * 0.25 * 0.25 / 2).epsilon(1e-15));
    CHECK(t.slope == 1.5);
    CHECK(t.curvature == rho);
    CHECK(t.multiplier == 1.5);
    t = Penalize(c, -1.0, lambda, rho);  // y = -3.5 < 0: psi = -lambda^2 / (2 rho)
    CHECK(t.value == -lambda * lambda / (2 * rho));
    CHECK(t.slope == 0.0);
    CHECK(t.curvature == 0.0);
    CHECK(t.multiplier == 0.0);
  }
  SECTION("equality") {
    c.type = ConstraintType::kEquality;
    const PenaltyTerm t = Penalize(c, -1.0, lambda, rho);
    CHECK(t.value == Approx(-lambda + rho / 2).epsilon(1e-15));
    CHECK(t.slope == lambda - rho);
    CHECK(t.curvature == rho);
  }
  SECTION("soft l1: the multiplier is capped at the weight, beyond it the slope is the weight") {
    c.soft = SoftPenalty::kL1;
    c.soft_weight = 2.0;
    const PenaltyTerm t = Penalize(c, 10.0, lambda, rho);
    CHECK(t.multiplier == 2.0);
    CHECK(t.slope == 2.0);
    CHECK(t.curvature == 0.0);
    // psi = w g - (w - lambda)^2 / (2 rho): the exact penalty w g less a constant
    CHECK(t.value == Approx(2.0 * 10.0 - 1.5 * 1.5 / (2 * rho)).epsilon(1e-15));
  }
  SECTION("soft l2") {
    c.soft = SoftPenalty::kL2;
    c.soft_weight = 3.0;
    PenaltyTerm t = Penalize(c, 0.5, lambda, rho);
    CHECK(t.value == 0.75);
    CHECK(t.slope == 3.0);
    CHECK(t.curvature == 6.0);
    t = Penalize(c, -0.5, lambda, rho);
    CHECK(t.value == 0.0);
    CHECK(t.slope == 0.0);
  }
}

TEST_CASE("the augmented cost's every block matches central differences", "[constraints]") {
  Fixture f;
  // A state bound across blocks 0 and 2 (pair (0, 2) by the outer product alone: it is linear),
  // a control equality with a lagged state (block 1 with u) and the carried past control, a
  // soft l1 ">=" (sign -1) and a soft l2 on a nonlinear function of lags.
  f.Add("a - lag(a, 2) - 0.1", ConstraintType::kInequality, ConstraintSteps::kStates, 1.0);
  f.Add("u*lag(b, 1) + a^2 - lag(u, 1) - 0.3", ConstraintType::kEquality,
        ConstraintSteps::kControls, 1.0);
  f.Add("sin(b) + w - 2", ConstraintType::kInequality, ConstraintSteps::kControls, -1.0,
        SoftPenalty::kL1, 5.0);
  f.Add("lag(a, 3)*b + u - 0.2", ConstraintType::kInequality, ConstraintSteps::kControls, 1.0,
        SoftPenalty::kL2, 2.0);
  f.Add("b*lag(b, 1) - 1", ConstraintType::kEquality, ConstraintSteps::kTerminal, 1.0);
  const int C = static_cast<int>(f.constraints.size());
  f.multipliers->lambda.setZero(kHorizon + 1, C);
  f.multipliers->penalty = Vector::Constant(C, 0.3);
  // Multipliers that keep every term on its smooth branch at the sampled points (|g| < ~3):
  // the hard inequality active (lambda + rho g > 0), the soft l1 inside (0, w).
  f.multipliers->lambda.col(0).setConstant(2.0);
  f.multipliers->lambda.col(1).setConstant(-0.7);
  f.multipliers->lambda.col(2).setConstant(2.5);
  f.multipliers->lambda.col(4).setConstant(0.4);
  std::mt19937 rng(7);
  const AugmentedLagrangianCost stage = f.Cost(false);
  const CostCoupling& c = stage.coupling();
  CHECK(std::find(c.state_pairs.begin(), c.state_pairs.end(), std::make_pair(0, 2)) !=
        c.state_pairs.end());
  CHECK(std::find(c.control_blocks.begin(), c.control_blocks.end(), 1) != c.control_blocks.end());
  CheckAgainstDifferences(stage, kN, kM, kK, rng, 3 * kDt);  // step 3: every stage term imposed
  const AugmentedLagrangianCost terminal = f.Cost(true);
  CheckAgainstDifferences(terminal, kN, 0, kK, rng, kHorizon * kDt);
}

TEST_CASE("inactive terms add nothing: the bits of the base cost", "[constraints]") {
  Fixture f;
  f.Add("a - 100", ConstraintType::kInequality, ConstraintSteps::kStates, 1.0);
  f.multipliers->lambda.setZero(kHorizon + 1, 1);
  f.multipliers->penalty = Vector::Constant(1, 1e3);
  const auto base = f.Base(false);
  const AugmentedLagrangianCost cost = f.Cost(false);
  WindowBuffer w(kN, kK);
  std::mt19937 rng(3);
  w.storage = RandomMatrix(rng, kN, kK + 1);
  const Vector u = RandomVector(rng, kM);
  CHECK(cost.Value(w.view(2 * kDt), u, nullptr) == base->Value(w.view(2 * kDt), u, nullptr));
  CostDerivatives a, b;
  a.Resize(kN, kM, kK + 1);
  b.Resize(kN, kM, kK + 1);
  cost.Derivatives(w.view(2 * kDt), u, a, nullptr);
  base->Derivatives(w.view(2 * kDt), u, b, nullptr);
  CHECK(a.state_gradient == b.state_gradient);
  CHECK(a.state_hessian == b.state_hessian);
  CHECK(a.control_hessian == b.control_hessian);
  CHECK(a.cross_hessian == b.cross_hessian);
  CHECK(a.control_gradient == b.control_gradient);
  CHECK(cost.coupling().empty());  // one block: the separable path stays
}

// A base cost that writes only some blocks (a quadratic cost on the current state leaves the
// delayed blocks alone) under a constraint on a delayed state: the solver reuses one
// CostDerivatives for every step, so a second call must give the bits of a fresh one.
TEST_CASE("repeated calls on one CostDerivatives give the same derivatives", "[constraints]") {
  Fixture f;
  f.Add("lag(a, 2) - 0.1", ConstraintType::kInequality, ConstraintSteps::kStates, 1.0);
  f.multipliers->lambda.setConstant(kHorizon + 1, 1, 2.0);
  f.multipliers->penalty = Vector::Constant(1, 3.0);
  const auto base = std::make_shared<QuadraticWindowCost>(
      Matrix::Identity(kN, kN), 0.1 * Matrix::Identity(kM, kM), Vector::Zero(kN),
      CostWindow::kCurrent, kK);
  const AugmentedLagrangianCost cost(base, f.constraints, false, kN, kM, kK, kHorizon, kDt,
                                     f.multipliers);
  std::mt19937 rng(5);
  WindowBuffer w(kN, kK);
  w.storage = RandomMatrix(rng, kN, kK + 1);
  const Vector u = RandomVector(rng, kM);
  CostDerivatives fresh, reused;
  for (CostDerivatives* d : {&fresh, &reused}) {
    d->Resize(kN, kM, kK + 1);
    d->FitCoupling(kN, kM, cost.coupling());
  }
  const auto scratch = cost.CreateScratch();
  cost.Derivatives(w.view(2 * kDt), u, reused, scratch.get());
  cost.Derivatives(w.view(2 * kDt), u, reused, scratch.get());
  cost.Derivatives(w.view(2 * kDt), u, fresh, nullptr);
  CHECK(reused.state_gradient == fresh.state_gradient);
  CHECK(reused.state_hessian == fresh.state_hessian);
  CHECK(reused.control_gradient == fresh.control_gradient);
  CHECK(fresh.state_hessian(0, 2 * kN) == 3.0);  // rho: the outer product of d g / d a at lag 2
  CheckAgainstDifferences(cost, kN, kM, kK, rng, 2 * kDt);
}

}  // namespace test
}  // namespace ddpd
