// SPDX-License-Identifier: BSD-3-Clause
// constraints.path, terminal and rate, and solver.constraints: each form compiles into
// Problem::constraints with the value lhs - rhs (the sign of >= in `sign`), the exact gradient
// (against central differences), the steps it holds at, its name and its blocks; a rate limit or
// a past control in a constraint makes an expression model carry u_{i-1}; the resolved config
// writes the new keys only for a config that has such constraints, and reads back the same.

#include <catch2/catch.hpp>
#include <cmath>

#include "ddpd/config/problem_config.hpp"
#include "ddpd/config/registry/problem_builder.hpp"

using namespace ddpd;
using namespace ddpd::io;

namespace {

// Built-in cstr (n = 4, m = 2), k = 2.
const std::string kCstr = R"(model:
  type: cstr
  dt: 0.05
  delay: 0.1
initial_state: [0.15, -0.03, 0.1, 0.0]
horizon: 20
cost:
  state_weight: 1
  control_weight: [0.1, 0.2]
  terminal_weight: 1
)";

// An expression model (n = 2, m = 1, k = 1 from its own lag(x1, 1)).
const std::string kDiscrete = R"(model:
  type: discrete
  dt: 0.1
  states: [x1, x2]
  controls: [u]
  parameters: {c: 0.5}
  equations:
    x1: x1 + 0.1*x2
    x2: 0.95*x2 + 0.05*lag(x1, 1) + 0.1*u
initial_state: [1.0, 0.0]
horizon: 10
cost:
  type: expression
  stage: x1^2 + 0.01*u^2
  terminal: x1^2
)";

// A window of n states and k + 1 blocks, newest (block 0) last in memory.
struct Window {
  int n, k;
  std::vector<double> data;
  Window(int n_, int k_) : n(n_), k(k_), data(static_cast<std::size_t>(n_ * (k_ + 1))) {
    for (std::size_t e = 0; e < data.size(); ++e) data[e] = 0.3 + 0.17 * std::sin(1.0 + e);
  }
  double& at(int block, int s) { return data[static_cast<std::size_t>((k - block) * n + s)]; }
  WindowView view() const { return WindowView(data.data() + k * n, n, k); }
};

double ValueOf(const WindowCost& f, const Window& w, const Vector& u) {
  return f.Value(w.view(), u, nullptr);
}

// The exact gradient against central differences in every state of every block and every
// control. h = 1e-6: the functions are polynomials and sines of O(1) values, so the truncation
// error h^2 |f'''| / 6 is ~1e-13 and the rounding error eps |f| / h ~1e-10; 1e-8 has margin for
// both and is far below any wrong entry (O(0.1) at least here).
void CheckGradient(const WindowCost& f, Window w, Vector u) {
  CostDerivatives d;
  d.Resize(w.n, static_cast<int>(u.size()), w.k + 1);
  d.FitCoupling(w.n, static_cast<int>(u.size()), f.coupling());
  f.Derivatives(w.view(), u, d, nullptr);
  constexpr double h = 1e-6;
  for (int j = 0; j <= w.k; ++j)
    for (int s = 0; s < w.n; ++s) {
      const double keep = w.at(j, s);
      w.at(j, s) = keep + h;
      const double up = ValueOf(f, w, u);
      w.at(j, s) = keep - h;
      const double down = ValueOf(f, w, u);
      w.at(j, s) = keep;
      INFO("block " << j << " state " << s);
      CHECK(d.state_gradient(s, j) == Approx((up - down) / (2 * h)).margin(1e-8));
    }
  for (Eigen::Index c = 0; c < u.size(); ++c) {
    const double keep = u[c];
    u[c] = keep + h;
    const double up = ValueOf(f, w, u);
    u[c] = keep - h;
    const double down = ValueOf(f, w, u);
    u[c] = keep;
    INFO("control " << c);
    CHECK(d.control_gradient[c] == Approx((up - down) / (2 * h)).margin(1e-8));
  }
}

ProblemConfig Parse(const std::string& yaml) { return ParseProblemConfig(yaml, "test.yaml"); }

std::vector<ConfigIssue> IssuesOf(const std::string& yaml) {
  try {
    Parse(yaml);
  } catch (const ConfigError& e) {
    return e.issues();
  }
  return {};
}

}  // namespace

TEST_CASE("path and terminal constraints compile to lhs - rhs with their sign, steps and blocks",
          "[config][constraints]") {
  const ProblemConfig config = Parse(kCstr + R"yaml(constraints:
  control: {lower: -1, upper: 1}
  path:
    - x4 <= 0.02
    - x1 + 0.5 >= 0
    - x1*x2 + sin(u2) == 0.1
    - {expr: "x3 - lag(x3, 2)", type: ">=", soft: {weight: 100, penalty: l2}}
    - {expr: "delay(x2, 0.05) - u1", type: "<=", soft: {weight: 3}}
  terminal:
    - x1^2 + x2 == 0
)yaml");
  const Problem problem = BuildProblem(config);
  REQUIRE(problem.constraints.size() == 6);
  const auto& c = problem.constraints;
  CHECK(c[0].name == "x4 <= 0.02");
  CHECK(c[1].name == "x1 + 0.5 >= 0");
  CHECK(c[2].name == "x1*x2 + sin(u2) == 0.1");
  CHECK(c[3].name == "x3 - lag(x3, 2) >= 0");
  CHECK(c[4].name == "delay(x2, 0.05) - u1 <= 0");
  CHECK(c[5].name == "x1^2 + x2 == 0");

  using S = ConstraintSteps;
  CHECK(c[0].steps == S::kStates);
  CHECK(c[1].steps == S::kStates);
  CHECK(c[2].steps == S::kControls);
  CHECK(c[3].steps == S::kStates);
  CHECK(c[4].steps == S::kControls);
  CHECK(c[5].steps == S::kTerminal);
  CHECK(c[0].sign == 1.0);
  CHECK(c[1].sign == -1.0);  // x1 + 0.5 >= 0 is -(x1 + 0.5 - 0) <= 0
  CHECK(c[2].sign == 1.0);
  CHECK(c[3].sign == -1.0);
  CHECK(c[2].type == ConstraintType::kEquality);
  CHECK(c[5].type == ConstraintType::kEquality);
  CHECK(c[0].type == ConstraintType::kInequality);
  CHECK(c[0].hard());
  CHECK(c[3].soft == SoftPenalty::kL2);
  CHECK(c[3].soft_weight == 100);
  CHECK(c[4].soft == SoftPenalty::kL1);  // the default penalty
  CHECK(c[4].soft_weight == 3);
  CHECK(c[0].blocks == std::vector<int>{0});
  CHECK(c[3].blocks == std::vector<int>{0, 2});
  CHECK(c[4].blocks == std::vector<int>{1});
  CHECK_FALSE(c[0].reads_controls);
  CHECK(c[2].reads_controls);
  CHECK(c[4].reads_controls);
  // The functions each steps kind needs (path_constraint.hpp).
  for (int e : {0, 1, 3}) {
    CHECK(c[e].stage);
    CHECK(c[e].terminal);
  }
  CHECK(c[2].stage);
  CHECK(c[5].terminal);
  CHECK_FALSE(c[5].stage);
  CHECK(c[0].ImposedAt(20, 20));
  CHECK_FALSE(c[0].ImposedAt(0, 20));
  CHECK(c[2].ImposedAt(0, 20));
  CHECK_FALSE(c[2].ImposedAt(20, 20));

  Window w(4, 2);
  Vector u(2);
  u << 0.4, -0.7;
  const Vector none(0);
  const auto x = [&w](int block, int s) { return w.at(block, s); };
  CHECK(ValueOf(*c[0].stage, w, u) == Approx(x(0, 3) - 0.02).epsilon(1e-15));
  CHECK(ValueOf(*c[0].terminal, w, none) == Approx(x(0, 3) - 0.02).epsilon(1e-15));
  CHECK(ValueOf(*c[1].stage, w, u) == Approx(x(0, 0) + 0.5).epsilon(1e-15));
  CHECK(ValueOf(*c[2].stage, w, u) ==
        Approx(x(0, 0) * x(0, 1) + std::sin(-0.7) - 0.1).epsilon(1e-15));
  CHECK(ValueOf(*c[3].stage, w, u) == Approx(x(0, 2) - x(2, 2)).epsilon(1e-15));
  CHECK(ValueOf(*c[4].stage, w, u) == Approx(x(1, 1) - 0.4).epsilon(1e-15));  // 0.05 s = 1 step
  CHECK(ValueOf(*c[5].terminal, w, none) == Approx(x(0, 0) * x(0, 0) + x(0, 1)).epsilon(1e-15));
  for (int e = 0; e < 5; ++e) {
    INFO("constraint " << c[e].name);
    CheckGradient(*c[e].stage, w, u);
  }
  CheckGradient(*c[0].terminal, w, none);
  CheckGradient(*c[5].terminal, w, none);
}

TEST_CASE("a rate limit is a pair of control inequalities on u - lag(u, 1), carried by the model",
          "[config][constraints]") {
  // Without constraints the model carries no past control.
  CHECK(BuildProblem(Parse(kDiscrete)).dynamics->control_history() == nullptr);

  const ProblemConfig config = Parse(kDiscrete + "constraints:\n  rate: {u: 0.25}\n");
  const Problem problem = BuildProblem(config);
  const ControlHistory* history = problem.dynamics->control_history();
  REQUIRE(history != nullptr);
  CHECK(history->controls == std::vector<int>{0});
  CHECK(history->longest_lag == std::vector<int>{1});
  REQUIRE(problem.constraints.size() == 2);
  const auto& up = problem.constraints[0];
  const auto& down = problem.constraints[1];
  CHECK(up.name == "rate u: u - lag(u, 1) <= 0.25");
  CHECK(down.name == "rate u: lag(u, 1) - u <= 0.25");
  for (const auto* c : {&up, &down}) {
    CHECK(c->steps == ConstraintSteps::kControls);
    CHECK(c->type == ConstraintType::kInequality);
    CHECK(c->sign == 1.0);
    CHECK(c->reads_controls);
    CHECK(c->blocks == std::vector<int>{0});  // u_{i-1} is carried in block 0
    CHECK(c->hard());
  }
  // The window: x1, x2 and the carried u_{i-1} (state 2), k = 1.
  REQUIRE(problem.state_dim() == 3);
  Window w(3, problem.num_delays());
  w.at(0, 2) = 0.6;
  Vector u(1);
  u << 0.2;
  CHECK(ValueOf(*up.stage, w, u) == Approx(0.2 - 0.6 - 0.25).epsilon(1e-15));
  CHECK(ValueOf(*down.stage, w, u) == Approx(0.6 - 0.2 - 0.25).epsilon(1e-15));
  CheckGradient(*up.stage, w, u);
  CheckGradient(*down.stage, w, u);
}

TEST_CASE("a past control in a path constraint makes the model carry it", "[config][constraints]") {
  const ProblemConfig config = Parse(kDiscrete + R"(constraints:
  path:
    - lag(u, 2) + c*x2 <= 1
)");
  const Problem problem = BuildProblem(config);
  const ControlHistory* history = problem.dynamics->control_history();
  REQUIRE(history != nullptr);
  CHECK(history->longest_lag == std::vector<int>{2});
  REQUIRE(problem.constraints.size() == 1);
  const Constraint& c = problem.constraints[0];
  // A past control has no terminal form: it holds with the controls, i = 0..N-1.
  CHECK(c.steps == ConstraintSteps::kControls);
  CHECK_FALSE(c.reads_controls);
  Window w(problem.state_dim(), problem.num_delays());
  Vector u(1);
  u << -0.3;
  // lag(u, 2) is the carried state 2 at block 1; the parameter c = 0.5.
  CHECK(ValueOf(*c.stage, w, u) == Approx(w.at(1, 2) + 0.5 * w.at(0, 1) - 1).epsilon(1e-15));
  CheckGradient(*c.stage, w, u);
}

TEST_CASE("solver.constraints is read, and written with the constraints only when there are any",
          "[config][constraints]") {
  const ProblemConfig plain = Parse(kCstr + "constraints: {control: {lower: -1, upper: 1}}\n");
  const nlohmann::json plain_json = ToJson(plain);
  CHECK_FALSE(plain_json["solver"].contains("constraints"));
  CHECK(plain_json["constraints"].size() == 1);  // control alone, as before
  CHECK_FALSE(ToJson(Parse(kCstr)).contains("constraints"));

  const std::string yaml = kCstr + R"(solver:
  constraints: {tolerance: 1e-4, initial_penalty: 2, penalty_factor: 5, max_penalty: 1e6,
                max_outer: 7, violation_ratio: 0.5}
constraints:
  path: ["x4 <= 0.02", {expr: x1, type: ">=", soft: {weight: 2}}]
  terminal: [x1 == 0]
)";
  const ProblemConfig config = Parse(yaml);
  const ConstraintOptions& o = config.solver.constraints;
  CHECK(o.tolerance == 1e-4);
  CHECK(o.initial_penalty == 2);
  CHECK(o.penalty_factor == 5);
  CHECK(o.max_penalty == 1e6);
  CHECK(o.max_outer == 7);
  CHECK(o.violation_ratio == 0.5);
  const nlohmann::json json = ToJson(config);
  CHECK(json["solver"]["constraints"]["max_outer"] == 7);
  CHECK(json["constraints"]["path"][0] == "x4 <= 0.02");
  CHECK(json["constraints"]["path"][1]["soft"]["penalty"] == "l1");
  CHECK(json["constraints"]["terminal"][0] == "x1 == 0");
  CHECK(json["constraints"]["rate"].empty());
  // The resolved config reads back as the same constraints.
  const ProblemConfig back = ParseProblemConfig(json.dump(), "back.yaml");
  CHECK(ToJson(back) == json);
  const Problem a = BuildProblem(config), b = BuildProblem(back);
  REQUIRE(a.constraints.size() == b.constraints.size());
  for (std::size_t e = 0; e < a.constraints.size(); ++e)
    CHECK(a.constraints[e].name == b.constraints[e].name);

  // Their rules are SolverOptions::Issues's, reported at the key.
  const auto issues = IssuesOf(kCstr + "solver: {constraints: {penalty_factor: 0.5}}\n");
  REQUIRE(issues.size() == 1);
  CHECK(issues[0].key == "solver.constraints.penalty_factor");
  CHECK(issues[0].line == 11);
}

TEST_CASE("a constraint's expression error names the column of the YAML scalar",
          "[config][constraints]") {
  // "  - x4 + x9 <= 1": the value starts at column 7, x9 at column 12.
  const auto issues = IssuesOf(kCstr + "constraints:\n  path:\n    - x4 + x9 <= 1\n");
  REQUIRE(issues.size() == 1);
  CHECK(issues[0].key == "constraints.path[0]");
  CHECK(issues[0].line == 13);
  CHECK(issues[0].column == 7);
  CHECK_THAT(issues[0].message, Catch::Contains("column 6 of the expression"));
  CHECK_THAT(issues[0].message, Catch::Contains("'x9'"));
}
