// SPDX-License-Identifier: BSD-3-Clause
// Bad constraints: sections run through the ddpd binary: every case exits 2 before any output,
// with the file:line:column of the offending expression or key and what was expected, and the
// output location stays empty. A valid constrained config passes `ddpd check`.

#include <catch2/catch.hpp>
#include <string>
#include <vector>

#include "cli_runner.hpp"

namespace fs = std::filesystem;

namespace {

// A small cstr problem (n = 4, m = 2, k = 2); each case appends a constraints: section.
const std::string kCstr = R"(model:
  type: cstr
  dt: 0.05
  delay: 0.1
initial_state: [0.15, -0.03, 0.1, 0.0]
horizon: 20
cost:
  state_weight: 1
  control_weight: [0.1, 0.2]
  terminal_weight: [1, 1, 1, 1]
solver:
  max_iterations: 3
)";
// Lines of kCstr: a section appended starts at line 13.

// A small discrete model with the control u (past controls can be carried).
const std::string kDiscrete = R"(model:
  type: discrete
  dt: 0.1
  states: [x1, x2]
  controls: [u]
  equations:
    x1: x1 + 0.1*x2
    x2: 0.95*x2 + 0.1*u
initial_state: [1.0, 0.0]
horizon: 10
cost:
  type: expression
  stage: x1^2 + 0.01*u^2
  terminal: x1^2
)";
// Lines of kDiscrete: a section appended starts at line 15.

struct BadCase {
  std::string name;
  std::string yaml;
  std::vector<std::string> expected;  // each must appear on stderr
};

std::vector<BadCase> Cases() {
  const std::string not_relation =
      "not an inequality or equality: write LHS <= RHS, LHS >= RHS or LHS == RHS";
  return {
      {"a strict inequality",
       kCstr + "constraints:\n  path:\n    - x4 < 0.02\n",
       {"config.yaml:15:7: constraints.path[0]: column 4 of the expression: " + not_relation,
        "a lone '<'"}},
      {"no operator",
       kCstr + "constraints:\n  path:\n    - x4 - 0.02\n",
       {"config.yaml:15:7: constraints.path[0]: " + not_relation, "found no <=, >= or =="}},
      {"two relations",
       kCstr + "constraints:\n  path:\n    - 0 <= x1 <= 1\n",
       {"config.yaml:15:7: constraints.path[0]: column 9 of the expression: " + not_relation}},
      {"a relation inside parentheses",
       kCstr + "constraints:\n  terminal:\n    - -(x1 >= 1)\n",
       {"config.yaml:15:7: constraints.terminal[0]: column 6 of the expression: " + not_relation}},
      {"a left side ending in an operator",
       kCstr + "constraints:\n  path:\n    - x1 * <= 1\n",
       {"config.yaml:15:7: constraints.path[0]: column 6 of the expression: " + not_relation}},
      {"an unknown name",
       kCstr + "constraints:\n  path:\n    - x4 + x9 <= 1\n",
       {"config.yaml:15:7: constraints.path[0]: column 6 of the expression: expected",
        "the unknown name 'x9'"}},
      {"an unknown name in the map form",
       kCstr + "constraints:\n  path:\n    - {expr: x4 + y, type: \"<=\"}\n",
       {"config.yaml:15:14: constraints.path[0].expr: column 6 of the expression",
        "the unknown name 'y'"}},
      {"a terminal constraint with a control",
       kCstr + "constraints:\n  terminal:\n    - x1 + u2 == 0\n",
       {"config.yaml:15:7: constraints.terminal[0]: column 6 of the expression",
        "a terminal constraint cannot read a control: at i = N there is none", "the control 'u2'"}},
      {"a terminal constraint with a past control",
       kDiscrete + "constraints:\n  terminal:\n    - lag(u, 1) <= 1\n",
       {"config.yaml:17:7: constraints.terminal[0]: column 5 of the expression",
        "a terminal constraint cannot read a control"}},
      {"a rate limit on an unknown control",
       kDiscrete + "constraints:\n  rate: {v: 0.1}\n",
       {"config.yaml:16:10: constraints.rate.v: expected a control of the model (u), found 'v'"}},
      {"a rate limit of zero",
       kDiscrete + "constraints:\n  rate: {u: 0}\n",
       {"config.yaml:16:13: constraints.rate.u: expected a rate limit r > 0", "found 0"}},
      {"a negative rate limit",
       kDiscrete + "constraints:\n  rate:\n    u: -0.5\n",
       {"config.yaml:17:8: constraints.rate.u: expected a rate limit r > 0", "found -0.5"}},
      {"a rate limit that is not a number",
       kDiscrete + "constraints:\n  rate: {u: fast}\n",
       {"config.yaml:16:13: constraints.rate.u: expected a number"}},
      {"a rate limit on a built-in model",
       kCstr + "constraints:\n  rate: {u1: 0.1}\n",
       {"config.yaml:14:10: constraints.rate.u1: expected no rate limit on a cstr model",
        "only expression models (type ode or discrete) carry past controls"}},
      {"a past control on a built-in model",
       kCstr + "constraints:\n  path:\n    - u1 - lag(u1, 1) <= 0.1\n",
       {"config.yaml:15:7: constraints.path[0]: column 6 of the expression",
        "a built-in model carries no past controls"}},
      {"soft without a weight",
       kCstr + "constraints:\n  path:\n    - {expr: x4, type: \"<=\", soft: {penalty: l2}}\n",
       {"config.yaml:15:36: constraints.path[0].soft.weight: missing required key"}},
      {"a soft weight of zero",
       kCstr + "constraints:\n  path:\n    - {expr: x4, type: \"<=\", soft: {weight: 0}}\n",
       {"config.yaml:15:45: constraints.path[0].soft.weight: expected a weight > 0"}},
      {"soft with an unknown penalty",
       kCstr + "constraints:\n  path:\n    - {expr: x4, type: \"<=\", soft: {weight: 1, penalty: "
               "huber}}\n",
       {"config.yaml:15:57: constraints.path[0].soft.penalty: expected one of l1, l2; found "
        "'huber'"}},
      {"the map form without a type",
       kCstr + "constraints:\n  path:\n    - {expr: x4}\n",
       {"config.yaml:15:7: constraints.path[0].type: missing required key"}},
      {"the map form with a strict type",
       kCstr + "constraints:\n  path:\n    - {expr: x4, type: \"<\"}\n",
       {"config.yaml:15:24: constraints.path[0].type: expected one of <=, >=, ==; found '<'"}},
      {"path is not a list",
       kCstr + "constraints:\n  path: x4 <= 1\n",
       {"config.yaml:14:9: constraints.path: expected a list of constraints"}},
      {"an entry that is a list",
       kCstr + "constraints:\n  path:\n    - [x4, 1]\n",
       {"config.yaml:15:7: constraints.path[0]: expected a constraint"}},
      {"an unknown key in solver.constraints",
       kCstr + "  constraints: {tolerence: 1e-4}\nconstraints:\n  path: [x4 <= 1]\n",
       {"config.yaml:13:17: solver.constraints.tolerence: unknown key", "tolerance"}},
      {"a penalty factor below 1",
       kCstr + "  constraints: {penalty_factor: 0.5}\nconstraints:\n  path: [x4 <= 1]\n",
       {"solver.constraints.penalty_factor: expected a number >= 1, found 0.5"}},
      {"max_outer of zero",
       kCstr + "  constraints: {max_outer: 0}\nconstraints:\n  path: [x4 <= 1]\n",
       {"solver.constraints.max_outer: expected an integer in 1..1000000"}},
  };
}

}  // namespace

TEST_CASE("every bad constraint exits 2 at the expression's file:line:col and writes nothing",
          "[cli][constraints]") {
  for (const auto& c : Cases()) {
    SECTION(c.name) {
      cli::TempDir tmp;
      const fs::path config = tmp.path / "config.yaml", out_parent = tmp.path / "o",
                     err = tmp.path / "stderr.txt";
      fs::create_directories(out_parent);
      cli::Write(config, c.yaml);
      const int code = cli::Run(
          "solve " + config.string() + " -q -o " + (out_parent / "r").string(), err.string());
      const std::string message = cli::Read(err);
      INFO("stderr:\n" << message);
      CHECK(code == 2);
      for (const auto& expected : c.expected) CHECK_THAT(message, Catch::Contains(expected));
      CHECK(fs::is_empty(out_parent));
    }
  }
}

TEST_CASE("a valid constrained config passes ddpd check", "[cli][constraints]") {
  cli::TempDir tmp;
  const fs::path config = tmp.path / "config.yaml";
  cli::Write(config, kDiscrete + R"yaml(constraints:
  path:
    - x1 >= -0.5
    - {expr: "u - 0.5*lag(x1, 1)", type: "<=", soft: {weight: 10, penalty: l2}}
  terminal:
    - x1 == 0
  rate: {u: 0.5}
)yaml");
  CHECK(cli::Run("check " + config.string() + " -q") == 0);
}
