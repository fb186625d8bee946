// SPDX-License-Identifier: BSD-3-Clause
// libFuzzer target: the expression language (src/ddpd/expr), parser and compiler. The input's
// first byte picks the model kind (discrete, ode euler, ode rk4); the rest is split at newlines
// into the equations of the states x and y and a cost expression (compiled as a stage and as a
// terminal cost). Model: states x, y; control u; parameters a = 0.5, tau = 0.2; dt = 0.1.
// The first byte's higher digits (data[0] / 3 % 4) add 0, 100, 3000 or 20000 controls c0, c1, ...
// and as many parameters q0, q1, ... that the equations may name (huge models: the compiler's
// tables and name checks must stay linear in them, within libFuzzer's -malloc_limit_mb).
// Whatever compiles is evaluated (Next, Jacobian, Hessian contraction, cost derivatives) at a
// fixed point. A clean ExpressionError is the expected answer to a bad input; any other
// exception, a crash or a sanitizer report is a finding, and so is an issue whose column lies
// outside its expression or an asymmetric Hessian contraction.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "ddpd/expr/expression_cost.hpp"
#include "ddpd/expr/expression_dynamics.hpp"
#include "fuzz_common.hpp"

using namespace ddpd;

namespace {

template <typename Body>
void ExpectCleanError(Body&& body, const std::vector<std::string>& texts) {
  try {
    body();
  } catch (const expr::ExpressionError& e) {
    fuzz::Check(!e.issues().empty(), "an ExpressionError without issues");
    for (const expr::ExpressionIssue& issue : e.issues()) {
      size_t longest = 0;
      for (const std::string& t : texts) longest = std::max(longest, t.size());
      fuzz::Check(issue.column >= 0 && static_cast<size_t>(issue.column) <= longest + 1,
                  "an issue column outside the expression: " + issue.ToString());
      fuzz::Check(!issue.expected.empty() && !issue.found.empty(),
                  "an issue without expected/found");
    }
  } catch (const std::exception& e) {
    fuzz::Finding(std::string("unexpected exception (not an ExpressionError): ") + e.what());
  } catch (...) {
    fuzz::Finding("unexpected exception of a non-std type");
  }
}

// Symmetric where finite (NaN entries compare unequal to themselves).
bool Symmetric(const Matrix& h) {
  for (Eigen::Index r = 0; r < h.rows(); ++r)
    for (Eigen::Index c = 0; c < r; ++c)
      if (std::isfinite(h(r, c)) && h(r, c) != h(c, r)) return false;
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const int mode = data[0] % 3;
  std::vector<std::string> lines(3);
  size_t line = 0;
  for (size_t i = 1; i < size; ++i) {
    if (data[i] == '\n' && line < 2) {
      ++line;
      continue;
    }
    lines[line] += static_cast<char>(data[i]);
  }
  expr::ModelSpec spec;
  spec.kind = mode == 0 ? expr::ModelSpec::Kind::kDiscrete : expr::ModelSpec::Kind::kOde;
  spec.method = mode == 2 ? expr::ModelSpec::Method::kRk4 : expr::ModelSpec::Method::kEuler;
  spec.dt = 0.1;
  spec.states = {"x", "y"};
  spec.controls = {"u"};
  spec.parameters = {{"a", 0.5}, {"tau", 0.2}};
  spec.equations = {{"x", lines[0]}, {"y", lines[1]}};
  constexpr int kExtra[] = {0, 100, 3000, 20000};
  const int extra = kExtra[(data[0] / 3) % 4];
  for (int i = 0; i < extra; ++i) {
    spec.controls.push_back("c" + std::to_string(i));
    spec.parameters.push_back({"q" + std::to_string(i), 0.01 * i});
  }
  // A tenth of the default: the largest model then compiles in well under libFuzzer's -timeout
  // even under the sanitizers; the budget's error is a clean one like any other.
  spec.compile_budget = expr::Graph::kDefaultBudget / 10;
  int k = 0;
  ExpectCleanError(
      [&] {
        const auto f = expr::CompileModel(spec);
        k = f->num_delays();
        // Past controls the equations read (dead time) are carried as states after x, y.
        const ControlHistory* history = f->control_history();
        const int n = 2 + (history ? static_cast<int>(history->controls.size()) : 0);
        fuzz::Check(f->state_dim() == n && f->control_dim() == 1 + extra, "wrong sizes");
        fuzz::Check(f->model_state_dim() == 2, "wrong model state count");
        fuzz::Check(!f->active_blocks().empty() && f->active_blocks().back() == k,
                    "active blocks do not end at k");
        if (k > 10000) return;  // a legitimately long window; the model itself does not depend on k
        if (extra > 100) return;  // dense s x s evaluation buffers: legitimately large
        Matrix window = Matrix::Constant(n, k + 1, 0.3);
        for (int j = 0; j <= k; ++j) window(1, j) = -0.2 + 0.01 * j;
        const WindowView w(window.data() + n * k, n, k);
        const Vector u = Vector::Constant(1 + extra, 0.7), lambda = Vector::Constant(n, 1.3);
        Vector next(n);
        Matrix jac(2, f->stacked_dim()), hess(f->stacked_dim(), f->stacked_dim());
        auto scratch = f->CreateScratch();
        f->NextAt(w, u, 0.4, next, scratch.get());
        f->JacobianAt(w, u, 0.4, jac, scratch.get());
        f->HessianContractionAt(w, u, 0.4, lambda, hess, scratch.get());
        fuzz::Check(Symmetric(hess), "the Hessian contraction is not symmetric");
        for (int h = 2; h < n; ++h)  // p next = the current control
          fuzz::Check(next[h] == u[history->controls[h - 2]], "a carried control is not copied");
      },
      lines);
  for (bool terminal : {false, true}) {
    expr::CostSpec cost;
    cost.states = spec.states;
    cost.controls = spec.controls;
    cost.parameters = spec.parameters;
    if (extra > 100) continue;  // the cost's dense m x m Hessian: legitimately large
    cost.expression = lines[2];
    cost.terminal = terminal;
    cost.num_delays = 2;
    cost.compile_budget = spec.compile_budget;
    ExpectCleanError(
        [&] {
          const auto c = expr::CompileCost(cost);
          Matrix window = Matrix::Constant(2, 3, 0.4);
          const WindowView w(window.data() + 4, 2, 2);
          const Vector u = terminal ? Vector() : Vector::Constant(1 + extra, -0.3);
          CostDerivatives d;
          d.Resize(2, terminal ? 0 : 1 + extra, 3);
          (void)c->ValueAt(w, u, 0.1, nullptr);
          c->DerivativesAt(w, u, 0.1, d, nullptr);
          fuzz::Check(Symmetric(d.state_hessian.leftCols(2)), "the cost Hessian is not symmetric");
        },
        {lines[2]});
  }
  return 0;
}
