// SPDX-License-Identifier: BSD-3-Clause
// Benchmark (prints a table; not a pass/fail test): the paper CSTR (configs/cstr_paper.yaml:
// k = 10, N = 100, full DDP) solved with the built-in EulerDiscretization(TwoStageCstr) and with
// the same equations as an expression ode (euler; rk4 for reference, a different map), and
// the per-call cost of Next, Jacobian and HessianContraction of each.
//   usage: bench_expression [ROUNDS]   (default 15; rounds alternate the models so that load
//   changes hit them alike; medians are printed)

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <string>
#include <vector>

#include "ddpd/solver/solver.hpp"
#include "expression_models.hpp"
#include "test_helpers.hpp"

using namespace ddpd;
using Clock = std::chrono::steady_clock;

namespace {

double Seconds(const std::function<void()>& body) {
  const auto start = Clock::now();
  body();
  return std::chrono::duration<double>(Clock::now() - start).count();
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

struct Candidate {
  std::string name;
  Problem problem;
  std::vector<double> solve_s, next_ns, jacobian_ns, hessian_ns;
  int iterations = 0;
  double cost = 0;
};

}  // namespace

int main(int argc, char** argv) {
  const int rounds = argc > 1 ? std::max(1, std::atoi(argv[1])) : 15;
  const int k = 10;
  std::vector<Candidate> candidates(3);
  candidates[0].name = "built-in cstr (euler)";
  candidates[0].problem = test::MakeCstrProblem(k);
  double compile_s[2];
  for (int c = 1; c <= 2; ++c) {
    const auto method = c == 1 ? expr::ModelSpec::Method::kEuler : expr::ModelSpec::Method::kRk4;
    candidates[c].name = c == 1 ? "expression ode, euler" : "expression ode, rk4";
    candidates[c].problem = test::MakeCstrProblem(k);
    std::shared_ptr<const expr::ExpressionDynamics> model;
    compile_s[c - 1] =
        Seconds([&] { model = expr::CompileModel(test::CstrOdeSpec(0.05, 0.5, method)); });
    std::printf(
        "%-24s compile %.2f ms; instructions: Next %d, Jacobian %d, Hessian %d; active blocks "
        "%zu\n",
        candidates[c].name.c_str(), 1e3 * compile_s[c - 1], model->next_instructions(),
        model->jacobian_instructions(), model->hessian_instructions(),
        model->active_blocks().size());
    candidates[c].problem.dynamics = model;
  }
  const Matrix u0 = Matrix::Zero(2, 100);
  const int calls = 20000;
  std::mt19937 rng(1);
  test::WindowBuffer w(4, k);
  w.storage = test::RandomMatrix(rng, 4, k + 1, -0.2, 0.3);
  const Vector u = test::RandomVector(rng, 2), lambda = test::RandomVector(rng, 4);
  volatile double sink = 0;
  for (int round = 0; round < rounds; ++round) {
    for (Candidate& c : candidates) {
      Solver solver(c.problem, SolverOptions{});
      SolveSummary summary;
      c.solve_s.push_back(Seconds([&] { summary = solver.Solve(u0); }));
      c.iterations = summary.iterations;
      c.cost = summary.final_cost;
      const DelayedDynamics& f = *c.problem.dynamics;
      auto scratch = f.CreateScratch();
      Vector next(4);
      Matrix jac(4, f.stacked_dim()), hess(f.stacked_dim(), f.stacked_dim());
      c.next_ns.push_back(1e9 / calls * Seconds([&] {
                            for (int i = 0; i < calls; ++i)
                              f.Next(w.view(), u, next, scratch.get());
                          }));
      c.jacobian_ns.push_back(1e9 / calls * Seconds([&] {
                                for (int i = 0; i < calls; ++i)
                                  f.Jacobian(w.view(), u, jac, scratch.get());
                              }));
      c.hessian_ns.push_back(1e9 / calls * Seconds([&] {
                               for (int i = 0; i < calls; ++i)
                                 f.HessianContraction(w.view(), u, lambda, hess, scratch.get());
                             }));
      sink = sink + next[0] + jac(0, 0) + hess(0, 0);
    }
  }
  std::printf("\npaper CSTR, k = %d, N = 100, full DDP; medians of %d rounds\n", k, rounds);
  std::printf("%-24s %10s %6s %14s %9s %11s %10s %8s\n", "model", "solve_ms", "iters", "J",
              "Next_ns", "Jacobian_ns", "Hessian_ns", "solve/ref");
  const double reference = Median(candidates[0].solve_s);
  for (const Candidate& c : candidates)
    std::printf("%-24s %10.3f %6d %14.10f %9.1f %11.1f %10.1f %8.2f\n", c.name.c_str(),
                1e3 * Median(c.solve_s), c.iterations, c.cost, Median(c.next_ns),
                Median(c.jacobian_ns), Median(c.hessian_ns), Median(c.solve_s) / reference);
  return 0;
}
