// SPDX-License-Identifier: BSD-3-Clause
// The first-order certificate (support/lagrangian_certificate.hpp) checked against central
// differences of the Lagrangian J + sum lambda g, evaluated here by a plain rollout of values
// only, on small smooth delayed problems with constraints of every kind (states with lags,
// controls, terminal, ">=" signs, an input delay carried in the state); and its bookkeeping
// (projection by the box, active and inactive multipliers, violation) on hand-set tables.

#include <catch2/catch.hpp>
#include <random>

#include "constraint_builders.hpp"
#include "ddpd/expr/expression_dynamics.hpp"
#include "lagrangian_certificate.hpp"
#include "test_helpers.hpp"

namespace ddpd {
namespace test {
namespace {

// States (n x (N + 1 + k)) of controls from problem's history, by Next alone.
Matrix Rollout(const Problem& problem, const Matrix& controls) {
  const int n = problem.state_dim(), k = problem.num_delays(), N = problem.horizon;
  Matrix x(n, N + 1 + k);
  for (int j = 0; j <= k; ++j) x.col(k - j) = problem.initial_history.col(j);
  Vector next(n);
  for (int i = 0; i < N; ++i) {
    const WindowView w(x.data() + (i + k) * n, n, k, i * problem.time_step);
    problem.dynamics->Next(w, controls.col(i), next, nullptr);
    x.col(i + 1 + k) = next;
  }
  return x;
}

// J + sum lambda g of controls, every term a value.
double Lagrangian(const Problem& problem, const ConstraintTable& table, const Matrix& controls) {
  const int n = problem.state_dim(), k = problem.num_delays(), N = problem.horizon;
  const Matrix x = Rollout(problem, controls);
  double sum = 0;
  for (int i = 0; i <= N; ++i) {
    const WindowView w(x.data() + (i + k) * n, n, k, i * problem.time_step);
    sum += i < N ? problem.stage_cost->Value(w, controls.col(i), nullptr)
                 : problem.terminal_cost->Value(w, Vector(), nullptr);
    for (int c = 0; c < static_cast<int>(problem.constraints.size()); ++c)
      if (problem.constraints[c].ImposedAt(i, N))
        sum += table.multiplier(i, c) * ConstraintValue(problem, x, controls, c, i);
  }
  return sum;
}

// A table of random multipliers (imposed steps only) and the values at states, controls.
ConstraintTable RandomTable(std::mt19937& rng, const Problem& problem, const Matrix& states,
                            const Matrix& controls) {
  const int N = problem.horizon, C = static_cast<int>(problem.constraints.size());
  ConstraintTable t;
  t.value = Matrix::Zero(N + 1, C);
  t.multiplier = Matrix::Zero(N + 1, C);
  t.imposed.setConstant(N + 1, C, false);
  std::uniform_real_distribution<double> dist(-1.0, 2.0);
  for (int c = 0; c < C; ++c)
    for (int i = 0; i <= N; ++i)
      if (problem.constraints[c].ImposedAt(i, N)) {
        t.imposed(i, c) = true;
        t.multiplier(i, c) = dist(rng);
        t.value(i, c) = ConstraintValue(problem, states, controls, c, i);
      }
  return t;
}

struct SmoothCase {
  const char* name;
  Problem problem;
};

// A discrete model reading lags 1 and 3 (Euler steps of smooth right-hand sides), a cost with a
// lag, constraints of each kind.
SmoothCase TwoDelayCase() {
  SmoothCase c{"two delays", {}};
  Problem& p = c.problem;
  expr::ModelSpec spec;
  spec.kind = expr::ModelSpec::Kind::kDiscrete;
  spec.states = {"a", "b", "c"};
  spec.controls = {"u", "w"};
  spec.equations = {
      {"a", "a + 0.1*(-a + sin(lag(b, 1))*u + 0.7*a*b - 0.1*lag(a, 3)^2)"},
      {"b", "b + 0.1*(-0.5*b + tanh(lag(a, 3) - c) + w*c/(2 + b^2))"},
      {"c", "c + 0.1*(atan(w*c) - c + 0.3*cos(a) + u*w)"},
  };
  p.dynamics = expr::CompileModel(spec);
  REQUIRE(p.num_delays() == 3);
  p.state_names = {"a", "b", "c"};
  p.control_names = {"u", "w"};
  p.horizon = 7;
  p.time_step = 0.1;
  std::mt19937 rng(11);
  p.initial_history = RandomMatrix(rng, 3, p.num_delays() + 1, -0.3, 0.3);
  p.stage_cost = ExpressionCostIn(p, "a^2 + 0.5*b^2 + c^2 + 0.3*u^2 + 0.2*w^2 + (a - lag(a, 2))^2",
                                  false, true);
  p.terminal_cost = ExpressionCostIn(p, "2*a^2 + b^2 + c^2 + a*lag(c, 3)", true, true);
  p.constraints = {
      ExpressionConstraint(p, "a - 0.3*lag(b, 1) - 0.1", ConstraintSteps::kStates,
                           ConstraintType::kInequality, 1.0, true),
      ExpressionConstraint(p, "b^2 + sin(c) - 0.2", ConstraintSteps::kStates,
                           ConstraintType::kInequality, -1.0, true),
      ExpressionConstraint(p, "u*a + w^2 - 0.1*lag(c, 2)", ConstraintSteps::kControls,
                           ConstraintType::kInequality, 1.0, true),
      ExpressionConstraint(p, "a + c*lag(b, 3) - 0.05", ConstraintSteps::kTerminal,
                           ConstraintType::kEquality, 1.0, true),
  };
  return c;
}

// A discrete model reading u_{i-2} (carried in the state) and p_{i-2}; a rate constraint on
// the carried control.
SmoothCase InputDelayCase() {
  SmoothCase c{"input delay", {}};
  Problem& p = c.problem;
  expr::ModelSpec spec;
  spec.kind = expr::ModelSpec::Kind::kDiscrete;
  spec.states = {"p", "v"};
  spec.controls = {"u"};
  spec.equations = {{"p", "p + 0.1*v + 0.05*sin(lag(p, 2))"},
                    {"v", "v + 0.1*(tanh(lag(u, 2)) - 0.5*lag(p, 1)) + 0.02*v^2*u"}};
  p.dynamics = expr::CompileModel(spec);
  REQUIRE(p.dynamics->control_history() != nullptr);
  p.state_names = {"p", "v"};
  p.control_names = {"u"};
  p.horizon = 9;
  p.time_step = 0.1;
  std::mt19937 rng(12);
  p.initial_history = RandomMatrix(rng, p.state_dim(), p.num_delays() + 1, -0.4, 0.4);
  p.stage_cost = ExpressionCostIn(p, "p^2 + 0.1*v^2 + 0.5*u^2", false, true);
  p.terminal_cost = ExpressionCostIn(p, "p^2 + v^2", true, true);
  p.constraints = {
      ExpressionConstraint(p, "u - lag(u, 1) - 0.1", ConstraintSteps::kControls,
                           ConstraintType::kInequality, 1.0, true),
      ExpressionConstraint(p, "v + lag(p, 2)", ConstraintSteps::kStates,
                           ConstraintType::kInequality, -1.0, true),
      ExpressionConstraint(p, "p*v", ConstraintSteps::kTerminal, ConstraintType::kEquality, 1.0,
                           true),
  };
  return c;
}

TEST_CASE("the certificate's Lagrangian gradient matches central differences",
          "[constraints][certificate]") {
  const int which = GENERATE(0, 1);
  SmoothCase sc = which == 0 ? TwoDelayCase() : InputDelayCase();
  const Problem& problem = sc.problem;
  INFO(sc.name);
  REQUIRE(problem.Validate().empty());
  std::mt19937 rng(100 + which);
  const Matrix controls = RandomMatrix(rng, problem.control_dim(), problem.horizon, -0.5, 0.5);
  const Matrix states = Rollout(problem, controls);
  const ConstraintTable table = RandomTable(rng, problem, states, controls);

  const LagrangianCertificate cert = CertifyFirstOrder(problem, states, controls, table, 1e-6);
  CHECK(cert.dynamics_defect == 0);  // the same Next on the same inputs
  CHECK(cert.value_mismatch == 0);   // the same values
  CHECK(cert.unimposed_multiplier == 0);

  const Vector u0 = Eigen::Map<const Vector>(controls.data(), controls.size());
  auto f = [&](const Vector& u) {
    return Lagrangian(problem, table,
                      Eigen::Map<const Matrix>(u.data(), controls.rows(), controls.cols()));
  };
  const Vector analytic = Eigen::Map<const Vector>(cert.gradient.data(), cert.gradient.size());
  // Unit-scale smooth functions of O(10) terms: h = 1e-5 leaves truncation h^2/6 |f'''| ~ 1e-11
  // and rounding eps |Lag| / h ~ 1e-10; a lost term (a lag block, a multiplier, the sign, the
  // carried control's copy row) is O(1e-2) or more.
  const DerivativeError e = CheckGradient(f, u0, analytic, 1e-5);
  INFO("max abs error " << e.max_abs << " at " << e.col << ", scale " << e.scale);
  CHECK(e.max_rel < 1e-7);
  CHECK(e.scale > 0.1);  // a gradient to compare, not zeros

  // J alone: the cost recomputed matches the values' sum with zero multipliers.
  ConstraintTable zero = table;
  zero.multiplier.setZero();
  CHECK(CertifyFirstOrder(problem, states, controls, zero, 1e-6).cost ==
        Approx(Lagrangian(problem, zero, controls)).epsilon(1e-14));
  CHECK(cert.cost == Approx(Lagrangian(problem, zero, controls)).epsilon(1e-14));
}

TEST_CASE("the certificate projects by the box and sorts multipliers by activity",
          "[constraints][certificate]") {
  SmoothCase sc = TwoDelayCase();
  Problem& problem = sc.problem;
  std::mt19937 rng(7);
  Matrix controls = RandomMatrix(rng, problem.control_dim(), problem.horizon, -0.5, 0.5);
  problem.control_bounds.lower = Vector::Constant(2, -0.2);
  problem.control_bounds.upper = Vector::Constant(2, 0.2);
  for (Eigen::Index i = 0; i < controls.size(); ++i)
    controls(i) = std::clamp(controls(i), -0.2, 0.2);
  const Matrix states = Rollout(problem, controls);
  const ConstraintTable table = RandomTable(rng, problem, states, controls);
  const LagrangianCertificate cert = CertifyFirstOrder(problem, states, controls, table, 1e-6);

  // The projection, written out.
  double worst = 0;
  int at_bound = 0, dropped = 0;
  for (int i = 0; i < problem.horizon; ++i)
    for (int r = 0; r < 2; ++r) {
      const double g = cert.gradient(r, i), u = controls(r, i);
      double projected = g;
      if (u == -0.2) projected = std::min(g, 0.0);
      if (u == 0.2) projected = std::max(g, 0.0);
      at_bound += u == -0.2 || u == 0.2;
      dropped += projected == 0 && g != 0;
      worst = std::max(worst, std::abs(projected));
    }
  REQUIRE(at_bound > 0);
  REQUIRE(dropped > 0);  // some bound's derivative pushes outwards: the case is exercised
  CHECK(cert.stationarity == worst / (1 + std::abs(cert.cost)));

  // Activity and violation, recounted from the table's values.
  int active = 0, inactive = 0;
  double min_active = INFINITY, max_inactive = 0, violation = 0;
  for (int c = 0; c < 4; ++c)
    for (int i = 0; i <= problem.horizon; ++i) {
      if (!table.imposed(i, c)) continue;
      const double g = table.value(i, c), l = table.multiplier(i, c);
      if (problem.constraints[c].type == ConstraintType::kEquality) {
        violation = std::max(violation, std::abs(g));
        continue;
      }
      violation = std::max(violation, g);
      if (g >= -1e-6) {
        ++active;
        min_active = std::min(min_active, l);
      } else {
        ++inactive;
        max_inactive = std::max(max_inactive, std::abs(l));
      }
    }
  REQUIRE(active > 0);
  REQUIRE(inactive > 0);
  CHECK(cert.active == active);
  CHECK(cert.inactive == inactive);
  CHECK(cert.min_active_multiplier == min_active);
  CHECK(cert.max_inactive_multiplier == max_inactive);
  CHECK(cert.max_violation == violation);
  CHECK(cert.max_violation > 0);

  // A multiplier where the constraint is not imposed, a wrong value and wrong states are seen.
  ConstraintTable bad = table;
  bad.multiplier(0, 0) = 0.5;  // kStates is not imposed at i = 0
  bad.value(3, 1) += 1e-3;
  Matrix moved = states;
  moved(0, moved.cols() - 1) += 2e-3;
  const LagrangianCertificate b = CertifyFirstOrder(problem, moved, controls, bad, 1e-6);
  CHECK(b.unimposed_multiplier == 0.5);
  CHECK(b.value_mismatch > 0.9e-3);
  CHECK(b.dynamics_defect == Approx(2e-3).epsilon(1e-9));
}

}  // namespace
}  // namespace test
}  // namespace ddpd
