// SPDX-License-Identifier: BSD-3-Clause
// Config reader: valid specs resolve to the right structs; each bad one is rejected with an
// issue naming the key, the line, what was expected and what was found.

#include <catch2/catch.hpp>

#include "ddpd/config/problem_config.hpp"
#include "ddpd/config/registry/cost_types/quadratic.hpp"

using namespace ddpd;
using namespace ddpd::io;

namespace {

const char* kValid = R"(model:
  type: cstr
  dt: 0.05
  delay: 0.1
initial_state: [0.15, -0.03, 0.1, 0.0]
horizon: 20
cost:
  state_weight: 1
  control_weight: [0.1, 0.2]
  terminal_weight: [[2, 1, 0, 0], [1, 2, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]
)";

std::vector<ConfigIssue> IssuesOf(const std::string& yaml,
                                  const std::vector<std::string>& sets = {}) {
  std::vector<Override> overrides;
  for (const auto& s : sets) overrides.push_back(ParseOverride(s));
  try {
    ParseProblemConfig(yaml, "test.yaml", overrides);
  } catch (const ConfigError& e) {
    return e.issues();
  }
  return {};
}

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  REQUIRE(at != std::string::npos);
  return text.replace(at, from.size(), to);
}

}  // namespace

TEST_CASE("a valid config resolves every default") {
  const ProblemConfig c = ParseProblemConfig(kValid, "test.yaml");
  CHECK(c.model.delay_steps == 2);
  CHECK(c.initial_history.cols() == 3);
  CHECK(c.cost.As<QuadraticCostSpec>()->state_weight.isApprox(Matrix::Identity(4, 4)));
  CHECK(c.cost.As<QuadraticCostSpec>()->control_weight(1, 1) == 0.2);
  CHECK(c.cost.As<QuadraticCostSpec>()->terminal_weight(0, 1) == 1.0);
  CHECK(c.cost.As<QuadraticCostSpec>()->window == CostWindow::kHistory);
  CHECK(c.solver.method == Method::kDdp);
  CHECK(c.solver.regularization.type == RegularizationType::kState);
  CHECK(c.solver.line_search.alphas.size() == 11);
  CHECK(c.solver.line_search.max_alpha == 4.0);  // the step expansion is on by default
  CHECK(c.output.directory == "out/test");
  CHECK(c.output.format == "both");
  const auto json = ToJson(c);
  CHECK(json["solver"]["regularization"]["max"] == 1e10);
  CHECK(json["solver"]["line_search"]["max_alpha"] == 4.0);
  // Read, validated against [1, 1024] elsewhere, and echoed as given.
  const ProblemConfig set =
      ParseProblemConfig(kValid, "test.yaml", {ParseOverride("solver.line_search.max_alpha=16")});
  CHECK(set.solver.line_search.max_alpha == 16.0);
  CHECK(ToJson(set)["solver"]["line_search"]["max_alpha"] == 16.0);
  CHECK(ProblemJson(c)["delay_steps"] == 2);  // derived: not a key of the config
  CHECK_FALSE(json["model"].contains("delay_steps"));
}

TEST_CASE("command-line overrides replace values and create missing optional keys") {
  std::vector<Override> sets{ParseOverride("model.delay=0.25"), ParseOverride("solver.method=ilqr"),
                             ParseOverride("cost.target=[1, 2, 3, 4]"),
                             ParseOverride("solver.line_search.type=fixed"),
                             ParseOverride("solver.line_search.alpha=0.4")};
  const ProblemConfig c = ParseProblemConfig(kValid, "test.yaml", sets);
  CHECK(c.model.delay_steps == 5);
  CHECK(c.solver.method == Method::kIlqr);
  CHECK(c.cost.As<QuadraticCostSpec>()->target[3] == 4.0);
  CHECK(c.solver.line_search.type == LineSearchType::kFixed);
  CHECK(c.solver.line_search.alpha == 0.4);
}

TEST_CASE("a delay is a whole number of steps up to 1e-9 steps (core/delay_steps.hpp)") {
  // 0.3 / 0.1 = 2.9999999999999996
  const auto whole = ParseProblemConfig(
      kValid, "test.yaml", {ParseOverride("model.dt=0.1"), ParseOverride("model.delay=0.3")});
  CHECK(whole.model.delay_steps == 3);
  CHECK_FALSE(ddpd::io::HasFractionalDelay(whole.model));
  // Beyond the tolerance it lies between slots: the cstr reads it interpolated, and its window
  // k is the oldest slot read (linear: floor + 1, cubic: floor + 2).
  const auto fractional = ParseProblemConfig(
      kValid, "test.yaml",
      {ParseOverride("model.dt=0.1"), ParseOverride("model.delay=0.3000000003")});
  CHECK(fractional.model.delay_steps == 4);
  CHECK(ddpd::io::HasFractionalDelay(fractional.model));
  CHECK(ParseProblemConfig(
            kValid, "test.yaml",
            {ParseOverride("model.delay=0.12"), ParseOverride("model.delay_interpolation=cubic")})
            .model.delay_steps == 4);
}

TEST_CASE("an initial_history is read newest first") {
  const std::string yaml = Replace(kValid, "initial_state: [0.15, -0.03, 0.1, 0.0]",
                                   "initial_history: [[1, 1, 1, 1], [2, 2, 2, 2], [3, 3, 3, 3]]");
  const ProblemConfig c = ParseProblemConfig(yaml, "test.yaml");
  CHECK(c.initial_history(0, 0) == 1.0);  // x_0
  CHECK(c.initial_history(0, 2) == 3.0);  // x_{-2}
}

TEST_CASE("a linear model takes k from the number of lag matrices") {
  const std::string yaml = R"(model:
  type: linear
  A: [[[1, 0.1], [0, 1]], [[0, 0], [0, 0]], [[0.1, 0], [0, 0]]]
  B: [[0], [1]]
initial_state: [1, 0]
horizon: 5
cost: {state_weight: 1, control_weight: 1, terminal_weight: 0}
)";
  const ProblemConfig c = ParseProblemConfig(yaml, "lin.yaml");
  CHECK(c.model.delay_steps == 2);
  CHECK(c.model.control_dim == 1);
  CHECK(c.model.dt == 1.0);
}

struct BadCase {
  const char* name;
  std::string yaml;
  std::vector<std::string> sets;
  const char* key;      // the key path the issue must name
  const char* message;  // a fragment of what it must say
  int line;             // expected 1-based line, 0 = not checked
};

TEST_CASE("bad configs are rejected with the key, the line, expected and found") {
  const std::string v = kValid;
  const std::vector<BadCase> cases = {
      {"unknown key with suggestion",
       Replace(v, "  delay: 0.1", "  delay: 0.1\n  dely: 3"),
       {},
       "model.dely",
       "did you mean 'delay'",
       5},
      {"unknown top-level key", v + "horizn: 3\n", {}, "horizn", "did you mean 'horizon'", 11},
      {"missing required key",
       Replace(v, "horizon: 20\n", ""),
       {},
       "horizon",
       "missing required key",
       0},
      {"missing model",
       Replace(
           Replace(Replace(Replace(v, "model:\n", ""), "  type: cstr\n", ""), "  dt: 0.05\n", ""),
           "  delay: 0.1\n", ""),
       {},
       "model",
       "missing required key",
       0},
      {"wrong choice",
       Replace(v, "type: cstr", "type: cstrr"),
       {},
       "model.type",
       "found 'cstrr'",
       2},
      {"negative dt",
       Replace(v, "dt: 0.05", "dt: -0.05"),
       {},
       "model.dt",
       "expected a number > 0",
       3},
      {"delay interpolation not a choice",
       Replace(v, "  delay: 0.1", "  delay: 0.12\n  delay_interpolation: quadratic"),
       {},
       "model.delay_interpolation",
       "expected one of linear, cubic; found 'quadratic'",
       5},
      {"negative delay",
       Replace(v, "delay: 0.1", "delay: -0.1"),
       {},
       "model.delay",
       "expected a delay >= 0",
       4},
      {"non-number", Replace(v, "dt: 0.05", "dt: fast"), {}, "model.dt", "found 'fast'", 3},
      {"NaN", Replace(v, "dt: 0.05", "dt: .nan"), {}, "model.dt", "expected a finite number", 3},
      {"wrong state size",
       Replace(v, "[0.15, -0.03, 0.1, 0.0]", "[0.15, -0.03]"),
       {},
       "initial_state",
       "expected a list of 4 numbers, found 2",
       5},
      {"both initial forms",
       v + "initial_history: [[0,0,0,0]]\n",
       {},
       "initial_history",
       "not both",
       0},
      {"history length",
       Replace(v, "initial_state: [0.15, -0.03, 0.1, 0.0]", "initial_history: [[0, 0, 0, 0]]"),
       {},
       "initial_history",
       "expected k+1 = 3 states",
       5},
      {"horizon zero",
       Replace(v, "horizon: 20", "horizon: 0"),
       {},
       "horizon",
       "expected an integer in 1..",
       6},
      {"horizon not integer",
       Replace(v, "horizon: 20", "horizon: 2.5"),
       {},
       "horizon",
       "expected an integer",
       6},
      {"negative weight",
       Replace(v, "state_weight: 1", "state_weight: -1"),
       {},
       "cost.state_weight",
       "positive semidefinite",
       8},
      {"asymmetric weight",
       Replace(v, "[[2, 1, 0, 0], [1, 2", "[[2, 1, 0, 0], [0, 2"),
       {},
       "cost.terminal_weight",
       "symmetric",
       10},
      {"indefinite weight",
       Replace(v, "[[2, 1, 0, 0], [1, 2", "[[1, 2, 0, 0], [2, 1"),
       {},
       "cost.terminal_weight",
       "smallest eigenvalue -1",
       10},
      {"weight size",
       Replace(v, "control_weight: [0.1, 0.2]", "control_weight: [0.1, 0.2, 0.3]"),
       {},
       "cost.control_weight",
       "expected a list of 2 numbers",
       9},
      {"target size", v + "  target: [1]\n", {}, "cost.target", "expected a list of 4 numbers", 11},
      {"wrong window",
       v + "  window: all\n",
       {},
       "cost.window",
       "expected one of history, current",
       11},
      {"solver method typo",
       v + "solver: {method: dpp}\n",
       {},
       "solver.method",
       "did you mean 'ddp'",
       11},
      {"alpha out of range",
       v + "solver: {line_search: {type: fixed, alpha: 0}}\n",
       {},
       "solver.line_search.alpha",
       "in (0, 1]",
       11},
      {"regularization factor",
       v + "solver:\n  regularization: {factor: 1}\n",
       {},
       "solver.regularization.factor",
       "a number >= 1.01",
       12},
      {"max_iterations",
       v + "solver: {max_iterations: -1}\n",
       {},
       "solver.max_iterations",
       "expected an integer in 0..",
       11},
      {"gauss-newton fallback word",
       v + "solver:\n  regularization: {gauss_newton_fallback: sometimes}\n",
       {},
       "solver.regularization.gauss_newton_fallback",
       "expected one of auto, always, never",
       12},
      {"negative kkt tolerance",
       v + "solver: {kkt_tolerance: -1.0e-9}\n",
       {},
       "solver.kkt_tolerance",
       "a number >= 0",
       11},
      {"initial controls size",
       v + "initial_controls: [1, 2, 3]\n",
       {},
       "initial_controls",
       "expected a list of 2 numbers",
       11},
      {"initial controls word",
       v + "initial_controls: zero\n",
       {},
       "initial_controls",
       "expected 'zeros'",
       11},
      {"output format",
       v + "output: {format: xml}\n",
       {},
       "output.format",
       "expected one of json, csv, both",
       11},
      {"section not a mapping", v + "solver: 3\n", {}, "solver", "expected a mapping", 11},
      {"--set bad value", v, {"model.delay=-0.33"}, "model.delay", "expected a delay >= 0", 0},
      {"--set unknown key", v, {"model.delya=0.2"}, "model.delya", "did you mean 'delay'", 0},
      {"--set below a scalar",
       v,
       {"horizon.steps=3"},
       "horizon",
       "expected an integer, found a mapping",
       0},
      {"--set below a list",
       v,
       {"initial_state.x=3"},
       "initial_state.x",
       "is a list, not a mapping",
       0},
  };
  for (const auto& c : cases) {
    SECTION(c.name) {
      const auto issues = IssuesOf(c.yaml, c.sets);
      REQUIRE(!issues.empty());
      bool found = false;
      for (const auto& issue : issues) {
        if (issue.key != c.key) continue;
        found = true;
        CHECK_THAT(issue.message, Catch::Contains(c.message));
        if (c.line > 0)
          CHECK(issue.location ==
                "test.yaml:" + std::to_string(issue.line) + ":" + std::to_string(issue.column));
        if (c.line > 0) CHECK(issue.line == c.line);
        if (!c.sets.empty()) CHECK_THAT(issue.location, Catch::StartsWith("--set "));
      }
      INFO("first issue: " << issues.front().ToString());
      CHECK(found);
    }
  }
}

TEST_CASE("all problems of one config are reported together") {
  std::string yaml = Replace(kValid, "dt: 0.05", "dt: x");
  yaml = Replace(yaml, "horizon: 20", "horizon: -3");
  yaml += "solver: {method: newton}\n";
  CHECK(IssuesOf(yaml).size() == 3);
}

TEST_CASE("YAML syntax errors and empty documents are issues, not crashes") {
  auto syntax = IssuesOf("model: {type: cstr\n  dt: 0.05");
  REQUIRE(syntax.size() == 1);
  CHECK_THAT(syntax[0].message, Catch::StartsWith("YAML syntax error"));
  CHECK_THAT(syntax[0].location, Catch::StartsWith("test.yaml:"));
  auto empty = IssuesOf("");
  REQUIRE(empty.size() == 1);
  CHECK_THAT(empty[0].message, Catch::Contains("empty"));
  auto list = IssuesOf("- 1\n- 2\n");
  REQUIRE(list.size() == 1);
  CHECK_THAT(list[0].message, Catch::Contains("expected a mapping at the top level"));
  CHECK_THROWS_AS(ParseOverride("novalue"), ConfigError);
}

TEST_CASE("a repeated key is reported at its second occurrence in every mapping") {
  const std::string v = kValid;
  SECTION("top level") {
    const auto issues = IssuesOf(v + "horizon: 30\n");
    REQUIRE(issues.size() == 1);
    CHECK(issues[0].key == "horizon");
    CHECK(issues[0].message == "duplicate key (first at line 6)");
    CHECK(issues[0].location == "test.yaml:11:1");
  }
  SECTION("nested mapping") {
    const auto issues = IssuesOf(Replace(v, "  dt: 0.05\n", "  dt: 0.05\n  dt: 0.1\n"));
    REQUIRE(issues.size() == 1);
    CHECK(issues[0].key == "model.dt");
    CHECK(issues[0].message == "duplicate key (first at line 3)");
    CHECK(issues[0].location == "test.yaml:4:3");
  }
  SECTION("flow mapping two levels down") {
    const auto issues =
        IssuesOf(v + "solver: {line_search: {type: fixed, alpha: 0.5, alpha: 0.4}}\n");
    REQUIRE(issues.size() == 1);
    CHECK(issues[0].key == "solver.line_search.alpha");
    CHECK(issues[0].location == "test.yaml:11:49");
  }
  SECTION("a --set on the repeated key still names the file position of the repeat") {
    const auto issues = IssuesOf(v + "horizon: 30\n", {"horizon=40"});
    REQUIRE(issues.size() == 1);
    CHECK(issues[0].location == "test.yaml:11:1");
  }
}
