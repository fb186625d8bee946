// SPDX-License-Identifier: BSD-3-Clause
// The expression language: what it accepts (numbers in every C form, precedence, pi,
// parameters) and every error class with its part, column and message text.

#include <catch2/catch.hpp>

#include "expression_models.hpp"
#include "test_helpers.hpp"

namespace ddpd {
namespace test {
namespace {

using expr::ExpressionError;
using expr::ExpressionIssue;
using expr::ModelSpec;
using expr::Part;

// A discrete model with states x1, x2, control u1, parameter g = 2 whose x1 equation is text
// (x2: x2). dt > 0 makes it an euler ode instead (delay() allowed).
ModelSpec Spec(const std::string& text, double dt = 0) {
  ModelSpec spec;
  spec.kind = dt > 0 ? ModelSpec::Kind::kOde : ModelSpec::Kind::kDiscrete;
  spec.dt = dt;
  spec.states = {"x1", "x2"};
  spec.controls = {"u1"};
  spec.parameters = {{"g", 2.0}};
  spec.equations = {{"x1", text}, {"x2", "x2"}};
  return spec;
}

std::vector<ExpressionIssue> Issues(const ModelSpec& spec) {
  try {
    expr::CompileModel(spec);
  } catch (const ExpressionError& e) {
    return e.issues();
  }
  return {};
}

// The single issue of compiling text as the x1 equation.
ExpressionIssue IssueOf(const std::string& text, double dt = 0) {
  const auto issues = Issues(Spec(text, dt));
  REQUIRE(issues.size() == 1);
  return issues[0];
}

// x1_{i+1} of the discrete model at x1 = 0.5, x2 = -1.5, u1 = 0.25.
double Evaluate(const std::string& text, std::vector<expr::NamedValue> parameters = {{"g", 2.0}}) {
  ModelSpec spec = Spec(text);
  spec.parameters = parameters;
  const auto f = expr::CompileModel(spec);
  WindowBuffer w(2, f->num_delays());
  for (int j = 0; j <= f->num_delays(); ++j) w.block(j) << 0.5, -1.5;
  Vector u(1), next(2);
  u << 0.25;
  f->Next(w.view(), u, next, nullptr);
  return next[0];
}

TEST_CASE("numbers in every C form, precedence and associativity", "[expr][language]") {
  // Exact binary fractions and integers: the results are exact.
  CHECK(Evaluate("1 + 1.5 + .5 + 1. + 1e-3*1000 + 2.5E+4 + 2.5e4 - 5e+4") == 5.0);
  CHECK(Evaluate("-x1^2") == -0.25);    // ^ binds tighter than unary minus
  CHECK(Evaluate("2^-1") == 0.5);       // a signed exponent
  CHECK(Evaluate("2^3^2") == 512.0);    // right-associative
  CHECK(Evaluate("8 - 4 - 2") == 2.0);  // left-associative
  CHECK(Evaluate("8 / 4 / 2") == 1.0);
  CHECK(Evaluate("x1 + x2*u1") == 0.5 - 0.375);
  CHECK(Evaluate("-(x1 - x2) * -2") == 4.0);
  CHECK(Evaluate("+x1") == 0.5);
  CHECK(Evaluate("pow(x1, 3) + atan2(0, 1)") == 0.125);
  CHECK(Evaluate("pi") == Approx(3.14159265358979).epsilon(1e-15));  // the double nearest pi
  CHECK(Evaluate("g*x1") == 1.0);
  CHECK(Evaluate("g*x1", {{"g", 3.0}}) == 1.5);           // parameters are overridable
  CHECK(Evaluate("lag(x1, g - 2) + lag(x1, 1)") == 1.0);  // a constant parameter expression
  CHECK(Evaluate("x1 + 1e-999") == 0.5);  // below the smallest double: 0, as IEEE rounds it
}

TEST_CASE("unknown names: column, expected, found and did-you-mean", "[expr][errors]") {
  const ExpressionIssue i = IssueOf("x1 + y2");
  CHECK(i.part == Part::kEquation);
  CHECK(i.name == "x1");
  CHECK(i.index == 0);
  CHECK(i.column == 6);
  CHECK(i.expected == "a state, control, parameter, t or pi");
  CHECK(i.found == "the unknown name 'y2'");
  CHECK(i.hint == "did you mean 'x2'?");
  CHECK(i.ToString() ==
        "equation 'x1', column 6: expected a state, control, parameter, t or pi, found the unknown "
        "name 'y2'; did you mean 'x2'?");
  CHECK(IssueOf("x1*uu").hint == "did you mean 'u1'?");  // controls
  CHECK(IssueOf("x1*gg").hint == "did you mean 'g'?");   // parameters
  CHECK(IssueOf("x1*tt").hint == "did you mean 't'?");
  CHECK(IssueOf("zzzzzz").hint == "");  // nothing close
  const ExpressionIssue f = IssueOf("2*sinn(x1)");
  CHECK(f.column == 3);
  CHECK(f.expected == "a function name before '('");
  CHECK(f.hint == "did you mean 'sin'?");
  const ExpressionIssue nocall = IssueOf("exp + 1");
  CHECK(nocall.column == 5);
  CHECK(nocall.expected == "'(' after the function 'exp'");
}

TEST_CASE("declared names: duplicates, reserved words, bad identifiers", "[expr][errors]") {
  ModelSpec spec = Spec("x1");
  spec.states = {"x1", "x2", "x1"};
  spec.equations.push_back({"x1", "x1"});
  auto issues = Issues(spec);
  REQUIRE(!issues.empty());
  CHECK(issues[0].part == Part::kStateName);
  CHECK(issues[0].index == 2);
  CHECK(issues[0].expected == "a state name used once");
  CHECK(issues[0].found == "'x1', already declared as state 0");

  spec = Spec("x1");
  spec.controls = {"x2"};  // a control named like a state
  issues = Issues(spec);
  REQUIRE(issues.size() == 1);
  CHECK(issues[0].part == Part::kControlName);
  CHECK(issues[0].found == "'x2', already declared as state 1");

  for (const char* reserved : {"t", "pi", "sin", "lag", "delay", "atan2"}) {
    spec = Spec("x1");
    spec.parameters = {{reserved, 1.0}};
    issues = Issues(spec);
    INFO(reserved);
    REQUIRE(issues.size() == 1);
    CHECK(issues[0].part == Part::kParameterName);
    CHECK(issues[0].index == 0);
    CHECK(issues[0].expected == "a parameter name that is not a function, lag, delay, t or pi");
    CHECK(issues[0].found == std::string("'") + reserved + "', which would shadow the built-in");
  }
  spec = Spec("x1");
  spec.controls = {"2u"};
  issues = Issues(spec);
  REQUIRE(issues.size() == 1);
  CHECK(issues[0].expected ==
        "a control name of letters, digits and '_', not starting with a digit");
  spec = Spec("x1");
  spec.parameters = {{"g", std::nan("")}};
  issues = Issues(spec);
  REQUIRE(issues.size() == 1);
  CHECK(issues[0].expected == "a finite value");
}

TEST_CASE("equations: missing, for an unknown state, twice", "[expr][errors]") {
  ModelSpec spec = Spec("x1");
  spec.equations = {{"x1", "x1"}, {"x3", "x2"}};
  auto issues = Issues(spec);
  REQUIRE(issues.size() == 2);
  CHECK(issues[0].part == Part::kEquation);
  CHECK(issues[0].index == 1);
  CHECK(issues[0].column == 0);
  CHECK(issues[0].expected == "an equation for a declared state");
  CHECK(issues[0].found == "the unknown state 'x3'");
  CHECK(issues[0].hint == "did you mean 'x1'?");
  CHECK(issues[1].part == Part::kStateName);
  CHECK(issues[1].index == 1);
  CHECK(issues[1].expected == "an equation for every state (x_{i+1})");
  CHECK(issues[1].found == "none for 'x2'");

  spec = Spec("x1");
  spec.equations.push_back({"x1", "x2"});
  issues = Issues(spec);
  REQUIRE(issues.size() == 1);
  CHECK(issues[0].index == 2);
  CHECK(issues[0].found == "a second equation for 'x1' (the first is equation 0)");
}

TEST_CASE("delays: negative, not a multiple of dt, not constant, of a control, lag rules",
          "[expr][errors]") {
  ExpressionIssue i = IssueOf("delay(x1, -0.1)", 0.05);
  CHECK(i.column == 11);
  CHECK(i.expected == "a delay >= 0 (seconds)");
  CHECK(i.found == "-0.1");
  // Between slots (2.4 steps): the interpolation of slots 2 and 3, no error.
  CHECK(expr::CompileModel(Spec("x2 + delay(x1, 0.12)", 0.05))->num_delays() == 3);
  i = IssueOf("delay(x1, x2)", 0.05);
  CHECK(i.column == 11);
  CHECK(i.expected == "model.max_delay (seconds) for a delay that varies");
  CHECK(i.found == "a delay that depends on states, controls or t, and no model.max_delay");
  i = IssueOf("lag(x1, x2)");
  CHECK(i.expected == "model.max_delay (steps) for a lag that varies");
  // A control may be delayed (dead time): carried in the state, no error.
  CHECK(Issues(Spec("delay(u1, 0.1)", 0.05)).empty());
  CHECK(Issues(Spec("lag(u1, 1)")).empty());
  i = IssueOf("lag(g, 1)");
  CHECK(i.column == 5);
  CHECK(i.expected == "a state or a control as the first argument of lag()");
  CHECK(i.found == "the parameter 'g'");
  i = IssueOf("lag(x1, 2.5)");
  CHECK(i.column == 9);
  CHECK(i.expected == "a non-negative whole number of steps");
  CHECK(i.found == "2.5");
  CHECK(IssueOf("lag(x1, -1)").found == "-1");
  CHECK(IssueOf("lag(x1, 1e7)").expected == "at most 1000000 steps");
  i = IssueOf("delay(x1, 0.1)");  // a discrete model has no dt
  CHECK(i.column == 1);
  CHECK(i.expected ==
        "lag(name, steps) (delay(name, seconds) needs an ode model with a time step dt)");
  CHECK(IssueOf("lag(x9, 1)").hint == "did you mean 'x1'?");
  CHECK(IssueOf("lag(x1 1)").expected == "',' and the number of steps");
  // 0.15 / 0.05 is 2.9999999999999996 in doubles: within 1e-9 of 3, so accepted as 3 steps.
  CHECK(expr::CompileModel(Spec("delay(x1, 0.15)", 0.05))->num_delays() == 3);
}

TEST_CASE("syntax errors, wrong argument counts, empty expressions", "[expr][errors]") {
  struct Case {
    const char* text;
    int column;
    const char* expected;
    const char* found;
  };
  const Case cases[] = {
      {"x1 +* 2", 5, "a number, a name or '('", "'*'"},
      {"(x1 + 2", 8, "')' to close the '(' at column 1", "the end of the expression"},
      {"x1 2", 4, "an operator or the end of the expression", "'2'"},
      {"x1 $ 2", 4, "a number, a name, an operator (+ - * / ^), '(', ')' or ','", "'$'"},
      {"x1 + 1e", 7, "digits after the exponent 'e'", "the end of the expression"},
      {"x1 + .", 6, "a digit before or after '.'", "'.'"},
      {"x1 )", 4, "an operator or the end of the expression", "')'"},
      {"sin(x1", 7, "',' or ')' to close the '(' at column 4", "the end of the expression"},
      {"atan2(x1)", 1, "atan2() with 2 arguments", "1 argument"},
      {"2 + sin(x1, x2)", 5, "sin() with 1 argument", "2 arguments"},
      {"pow()", 1, "pow() with 2 arguments", "0 arguments"},
      {"", 1, "an expression", "an empty string"},
      {"   ", 4, "an expression", "only spaces"},
      {"x1 + log(0)", 6, "a finite value", "-inf (a constant subexpression)"},
      {"x1 + 1/(g - 2)", 7, "a finite value", "inf (a constant subexpression)"},
      {"1e999", 1, "a finite number", "'1e999'"},
  };
  for (const Case& c : cases) {
    INFO("'" << c.text << "'");
    const ExpressionIssue i = IssueOf(c.text);
    CHECK(i.column == c.column);
    CHECK(i.expected == c.expected);
    CHECK(i.found == c.found);
  }
  const ExpressionIssue deep = IssueOf(std::string(300, '(') + "x1" + std::string(300, ')'));
  CHECK(deep.expected == "at most 256 nested levels");
  CHECK(deep.column == 257);
}

TEST_CASE("every equation's first error is reported at once", "[expr][errors]") {
  ModelSpec spec = Spec("x1 +");
  spec.equations[1].text = "x2 * y";
  const auto issues = Issues(spec);
  REQUIRE(issues.size() == 2);
  CHECK(issues[0].name == "x1");
  CHECK(issues[0].column == 5);
  CHECK(issues[1].name == "x2");
  CHECK(issues[1].column == 6);
  try {
    expr::CompileModel(spec);
  } catch (const ExpressionError& e) {
    CHECK(
        std::string(e.what()) ==
        "equation 'x1', column 5: expected a number, a name or '(', found the end of the "
        "expression\n"
        "equation 'x2', column 6: expected a state, control, parameter, t or pi, found the unknown "
        "name 'y'");
  }
}

TEST_CASE("costs: no control in a terminal cost, no lag beyond the window", "[expr][errors]") {
  expr::CostSpec spec;
  spec.states = {"x1", "x2"};
  spec.controls = {"u1"};
  spec.terminal = true;
  spec.expression = "x1^2 + u1^2";
  try {
    expr::CompileCost(spec);
    FAIL("no error");
  } catch (const ExpressionError& e) {
    REQUIRE(e.issues().size() == 1);
    const ExpressionIssue& i = e.issues()[0];
    CHECK(i.part == Part::kTerminalCost);
    CHECK(i.column == 8);
    CHECK(i.expected ==
          "no control in the terminal cost (it depends on the final state, parameters and t)");
    CHECK(i.found == "the control 'u1'");
    CHECK(i.ToString().rfind("terminal cost, column 8: expected no control", 0) == 0);
  }
  spec.terminal = false;
  spec.expression = "x1^2 + lag(x2, 1)";
  try {
    expr::CompileCost(spec);
    FAIL("no error");
  } catch (const ExpressionError& e) {
    REQUIRE(e.issues().size() == 1);
    CHECK(e.issues()[0].part == Part::kStageCost);
    CHECK(e.issues()[0].column == 8);
    CHECK(e.issues()[0].expected == "a lag of at most 0 steps (the model's window)");
    CHECK(e.issues()[0].found == "lag 1 of the state 'x2'");
    CHECK(e.issues()[0].hint.find("built-in model's window is its own delay") != std::string::npos);
  }
  // The column is the offending call's, not the first lag's.
  spec.num_delays = 2;
  spec.expression = "lag(x1, 2) + (x1 - lag(x2, 3))^2";
  try {
    expr::CompileCost(spec);
    FAIL("no error");
  } catch (const ExpressionError& e) {
    REQUIRE(e.issues().size() == 1);
    CHECK(e.issues()[0].column == 20);
    CHECK(e.issues()[0].found == "lag 3 of the state 'x2'");
  }
  spec.expression = "lag(x1, 2) + (x1 - lag(x2, 2))^2";
  CHECK(expr::CompileCost(spec)->coupling().state_pairs ==
        std::vector<std::pair<int, int>>{{0, 2}});
}

TEST_CASE("a model too large to compile within the budget is a clean error", "[expr][errors]") {
  // x_{i+1} = x * lag(x, 1) * ... * lag(x, 79): a dense 80 x 80 Hessian, ~0.5M units of work.
  std::string product = "x1";
  for (int l = 1; l < 80; ++l) product += "*lag(x1, " + std::to_string(l) + ")";
  ModelSpec spec = Spec(product);
  CHECK(expr::CompileModel(spec)->num_delays() == 79);  // within the default budget
  spec.compile_budget = 100000;
  const auto issues = Issues(spec);
  REQUIRE(issues.size() == 1);
  CHECK(issues[0].part == Part::kModel);
  CHECK(issues[0].ToString() ==
        "model: expected a model whose equations and their first and second derivatives take at "
        "most 100000 operations to build, found more (split the expressions or use fewer delayed "
        "states)");
}

}  // namespace
}  // namespace test
}  // namespace ddpd
