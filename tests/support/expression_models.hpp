// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Expression models shared by the expression tests and the benchmark: the paper's CSTR written
// as an ode (the equations of models/cstr.hpp, same parameters), the linear example of
// docs/expressions.md, and a nonlinear model with two distinct delays on different states using
// every function.

#include <string>

#include "ddpd/expr/expression_cost.hpp"
#include "ddpd/expr/expression_dynamics.hpp"

namespace ddpd::test {

// dx/dt of TwoStageCstr (models/cstr.hpp) with tau a parameter; R1, R2 are written out in
// full in each equation (hash-consing makes each one node).
inline expr::ModelSpec CstrOdeSpec(double dt, double tau, expr::ModelSpec::Method method) {
  expr::ModelSpec spec;
  spec.kind = expr::ModelSpec::Kind::kOde;
  spec.method = method;
  spec.dt = dt;
  spec.states = {"x1", "x2", "x3", "x4"};
  spec.controls = {"u1", "u2"};
  spec.parameters = {{"tau", tau}, {"gamma", 25.0}};
  const std::string r1 = "(x1 + 0.5)*exp(gamma*x2/(x2 + 2))";
  const std::string r2 = "(x3 + 0.25)*exp(gamma*x4/(x4 + 2))";
  spec.equations = {
      {"x1", "0.5 - x1 - " + r1},
      {"x2", "-2*(x2 + 0.25) - u1*(x2 + 0.25) + " + r1},
      {"x3", "delay(x1, tau) - x3 - " + r2 + " + 0.25"},
      {"x4", "delay(x2, tau) - 2*x4 - u2*(x4 + 0.25) + " + r2 + " - 0.25"},
  };
  return spec;
}

// The linear example: p_{i+1} = p + 0.1 v, v_{i+1} = v + 0.1 (u - 0.5 p_{i-3}).
inline expr::ModelSpec LinearDiscreteSpec() {
  expr::ModelSpec spec;
  spec.kind = expr::ModelSpec::Kind::kDiscrete;
  spec.states = {"p", "v"};
  spec.controls = {"u"};
  spec.equations = {{"p", "p + 0.1*v"}, {"v", "v + 0.1*(u - 0.5*lag(p, 3))"}};
  return spec;
}

// Three states, two controls; a is delayed by 0.3 s (3 steps) and b by 0.1 s (1 step), c not
// at all; every function of the language appears. Smooth on the whole sampling box of the tests
// (every log and sqrt argument and pow base stays >= 1).
inline expr::ModelSpec TwoDelaySpec(expr::ModelSpec::Kind kind, expr::ModelSpec::Method method) {
  expr::ModelSpec spec;
  spec.kind = kind;
  spec.method = method;
  spec.dt = 0.1;
  spec.states = {"a", "b", "c"};
  spec.controls = {"u", "w"};
  spec.parameters = {{"k1", 0.7}, {"da", 0.3}};
  const bool ode = kind == expr::ModelSpec::Kind::kOde;
  const std::string a_delayed = ode ? "delay(a, da)" : "lag(a, 3)";
  const std::string b_delayed = ode ? "delay(b, 0.1)" : "lag(b, 1)";
  spec.equations = {
      {"c", "atan2(a, 1 + b^2) - c^3/3 + pow(1.5 + sin(c), 1.2) + 0.1*cosh(0.3*" + a_delayed +
                ") + sqrt(2 + cos(b)) + log(3 + sinh(0.2*c)) + tan(0.2*a) + atan(w*c)"},
      {"a", "-a + sin(" + b_delayed + ")*u + k1*a*b - 0.1*" + a_delayed + "^2"},
      {"b", "-0.5*b + tanh(" + a_delayed + " - c) - exp(-a^2) + w*c/(2 + b^2) + (1.5 + a^2)^(b/4)"},
  };
  return spec;
}

}  // namespace ddpd::test
