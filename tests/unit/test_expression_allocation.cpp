// SPDX-License-Identifier: BSD-3-Clause
// Evaluating compiled expression models, costs and observations allocates nothing: Next,
// Jacobian and HessianContraction with the model's scratch, the cost's Value and Derivatives
// and the observation's Map and Jacobian with theirs, however many compiled programs a thread
// uses (tests/malloc_counter.hpp counts every heap allocation of this executable).

#include <array>
#include <catch2/catch.hpp>

#include "ddpd/plants/expression_observation.hpp"
#include "ddpd/solver/solver.hpp"
#include "expression_models.hpp"
#include "malloc_counter.hpp"
#include "test_helpers.hpp"

namespace ddpd {
namespace test {
namespace {

using expr::ModelSpec;

TEST_CASE("the allocation counter sees allocations", "[allocation]") {
  const long before = g_allocations.load();
  std::vector<double>* v = new std::vector<double>(10);
  g_sink = v->data();
  const long after = g_allocations.load();
  delete v;
  CHECK(after - before == 2);  // the vector object and its data
}

TEST_CASE("expression models: no allocation per Next, Jacobian, HessianContraction",
          "[allocation][expr]") {
  const std::vector<ModelSpec> specs = {
      CstrOdeSpec(0.05, 0.5, ModelSpec::Method::kEuler),
      CstrOdeSpec(0.05, 0.5, ModelSpec::Method::kRk4),
      TwoDelaySpec(ModelSpec::Kind::kDiscrete, ModelSpec::Method::kEuler), LinearDiscreteSpec()};
  std::mt19937 rng(1);
  for (const ModelSpec& spec : specs) {
    const auto f = expr::CompileModel(spec);
    const int n = f->state_dim(), size = f->stacked_dim();
    WindowBuffer w(n, f->num_delays());
    w.storage = RandomMatrix(rng, n, f->num_delays() + 1, -0.2, 0.3);
    const Vector u = RandomVector(rng, f->control_dim()), lambda = RandomVector(rng, n);
    Vector next(n);
    Matrix jac(n, size), hess(size, size);
    auto scratch = f->CreateScratch();
    const long before = g_allocations.load();
    for (int rep = 0; rep < 100; ++rep) {
      f->Next(w.view(), u, next, scratch.get());
      f->Jacobian(w.view(), u, jac, scratch.get());
      f->HessianContraction(w.view(), u, lambda, hess, scratch.get());
    }
    CHECK(g_allocations.load() == before);
    CHECK(next.allFinite());
    // Without scratch: the same numbers, on a temporary one.
    Vector next_temporary(n);
    Matrix jac_temporary(n, size), hess_temporary(size, size);
    f->Next(w.view(), u, next_temporary, nullptr);
    f->Jacobian(w.view(), u, jac_temporary, nullptr);
    f->HessianContraction(w.view(), u, lambda, hess_temporary, nullptr);
    CHECK(g_allocations.load() > before);
    CHECK(next_temporary == next);
    CHECK(jac_temporary == jac);
    CHECK(hess_temporary == hess);
  }
}

TEST_CASE("expression costs: no allocation per Value and Derivatives with their scratch",
          "[allocation][expr]") {
  expr::CostSpec spec;
  spec.states = {"x1", "x2"};
  spec.controls = {"u"};
  spec.num_delays = 3;
  spec.expression = "x1^2 + sin(x2)*u + exp(u)";
  const auto stage = expr::CompileCost(spec);
  spec.terminal = true;
  spec.expression = "cosh(x1 - x2)";
  const auto terminal = expr::CompileCost(spec);
  WindowBuffer w(2, 3);
  w.storage.setConstant(0.3);
  const Vector u = Vector::Constant(1, 0.2), none(0);
  CostDerivatives ds, dt;
  ds.Resize(2, 1, 4);
  dt.Resize(2, 0, 4);
  const auto stage_scratch = stage->CreateScratch(), terminal_scratch = terminal->CreateScratch();
  double sum = 0;
  const long before = g_allocations.load();
  for (int rep = 0; rep < 100; ++rep) {  // alternating, as a rollout does
    sum += stage->Value(w.view(), u, stage_scratch.get());
    sum += terminal->Value(w.view(), none, terminal_scratch.get());
    stage->Derivatives(w.view(), u, ds, stage_scratch.get());
    terminal->Derivatives(w.view(), none, dt, terminal_scratch.get());
  }
  CHECK(g_allocations.load() == before);
  // Without scratch: the same numbers, on temporary registers.
  CostDerivatives temporary;
  temporary.Resize(2, 1, 4);
  stage->Derivatives(w.view(), u, temporary, nullptr);
  CHECK(g_allocations.load() > before);
  CHECK(stage->Value(w.view(), u, nullptr) == stage->Value(w.view(), u, stage_scratch.get()));
  CHECK(temporary.control_hessian == ds.control_hessian);
  CHECK(temporary.state_gradient == ds.state_gradient);
  CHECK(std::isfinite(sum));
}

TEST_CASE("expression observations: no allocation per Map and Jacobian with their scratch",
          "[allocation][expr]") {
  // Nine observations of two programs each taking turns, as nine plants' samples on one thread.
  std::vector<std::unique_ptr<ExpressionObservation>> observations;
  std::vector<std::unique_ptr<ObservationScratch>> scratches;
  for (int o = 0; o < 9; ++o) {
    observations.push_back(std::make_unique<ExpressionObservation>(
        std::vector<std::string>{"x", "theta"},
        std::vector<std::string>{std::to_string(0.5 + 0.1 * o) + "*x", "0.9*sin(theta)",
                                 "-0.9*cos(theta)"},
        Vector::Zero(2)));
    scratches.push_back(observations.back()->CreateScratch());
  }
  const Vector x = (Vector(2) << 0.4, 2.0).finished();
  Vector y(3);
  Matrix H(3, 2);
  double sum = 0;
  const long before = g_allocations.load();
  for (int rep = 0; rep < 10; ++rep)
    for (size_t o = 0; o < observations.size(); ++o) {
      observations[o]->Map(x, y, scratches[o].get());
      observations[o]->Jacobian(x, H, scratches[o].get());
      sum += y.sum() + H.sum();
    }
  CHECK(g_allocations.load() == before);
  CHECK(std::isfinite(sum));
  // Without scratch: the same numbers, on temporary registers.
  Vector y_temporary(3);
  Matrix H_temporary(3, 2);
  observations[8]->Map(x, y_temporary, nullptr);
  observations[8]->Jacobian(x, H_temporary, nullptr);
  CHECK(g_allocations.load() > before);
  CHECK(y_temporary == y);
  CHECK(H_temporary == H);
  CHECK(y[0] == Approx(1.3 * 0.4).epsilon(1e-15));
}

TEST_CASE("solvers with expression costs taking turns on one thread allocate nothing",
          "[allocation][expr][solve]") {
  // Five problems with their own stage and terminal costs: 20 compiled programs on one thread,
  // more than a per-thread cache of 16 register arrays would hold, so each solve would find
  // its registers evicted by the others and make them again.
  const int k = 10;
  std::vector<Problem> problems;
  for (int p = 0; p < 5; ++p) {
    Problem problem = MakeCstrProblem(k, 40, 0.05, CostWindow::kCurrent);
    expr::CostSpec cost;
    cost.states = {"x1", "x2", "x3", "x4"};
    cost.controls = {"u1", "u2"};
    cost.num_delays = k;
    cost.parameters = {{"c", 1.0 + 0.1 * p}};
    cost.expression = "0.5*c*(x1^2 + x2^2 + x3^2 + x4^2) + 0.05*(u1^2 + u2^2)";
    problem.stage_cost = expr::CompileCost(cost);
    cost.terminal = true;
    cost.expression = "0.5*c*(x1^2 + x2^2 + x3^2 + x4^2)";
    problem.terminal_cost = expr::CompileCost(cost);
    problems.push_back(std::move(problem));
  }
  const SolverOptions options;
  std::vector<std::unique_ptr<Solver>> solvers;
  std::vector<SolveSummary> summaries(problems.size());
  for (size_t p = 0; p < problems.size(); ++p) {
    solvers.push_back(std::make_unique<Solver>(problems[p], options));
    summaries[p].history.reserve(options.max_iterations + 1);
  }
  const Matrix u0 = Matrix::Zero(2, problems[0].horizon);
  for (size_t p = 0; p < problems.size(); ++p)
    solvers[p]->Solve(problems[p].initial_history, u0, summaries[p]);
  for (int round = 0; round < 2; ++round)
    for (size_t p = 0; p < problems.size(); ++p) {
      const long before = g_allocations.load();
      solvers[p]->Solve(problems[p].initial_history, u0, summaries[p]);
      const long after = g_allocations.load();
      INFO("problem " << p << ", round " << round << ": " << summaries[p].Message());
      CHECK(summaries[p].status != SolverStatus::kNoFiniteSolution);
      CHECK(summaries[p].iterations > 1);
      CHECK(after - before == 0);
    }
}

TEST_CASE(
    "a solve with an expression model and expression costs allocates nothing inside iterations",
    "[allocation][expr][solve]") {
  // As test_no_allocation: the counter at each iteration callback must not move after
  // iteration 1 (Solve builds one vector before its loop), nor up to the return.
  const int k = 10;
  Problem problem = MakeCstrProblem(k, 100, 0.05, CostWindow::kCurrent);
  problem.dynamics = expr::CompileModel(CstrOdeSpec(0.05, 0.5, ModelSpec::Method::kEuler));
  expr::CostSpec cost;
  cost.states = {"x1", "x2", "x3", "x4"};
  cost.controls = {"u1", "u2"};
  cost.num_delays = k;
  cost.expression = "0.5*(x1^2 + x2^2 + x3^2 + x4^2) + 0.05*(u1^2 + u2^2)";
  problem.stage_cost = expr::CompileCost(cost);
  cost.terminal = true;
  cost.expression = "0.5*(x1^2 + x2^2 + x3^2 + x4^2)";
  problem.terminal_cost = expr::CompileCost(cost);
  std::array<long, 256> seen{};
  int calls = 0;
  Solver solver(problem, SolverOptions{});
  const Solver::IterationCallback callback = [&](const IterationRecord&) {
    if (calls < static_cast<int>(seen.size())) seen[calls++] = g_allocations.load();
  };
  const SolveSummary summary = solver.Solve(Matrix::Zero(2, problem.horizon), callback);
  const long after = g_allocations.load();
  INFO(summary.Message());
  REQUIRE(calls >= 3);
  for (int i = 2; i < calls; ++i) CHECK(seen[i] == seen[1]);
  CHECK(after == seen[calls - 1]);
}

TEST_CASE(
    "a discrete expression model with N = 1000 and lag(x, 50) solves without allocating "
    "inside iterations",
    "[allocation][expr][solve]") {
  // The size: k = 50 (only blocks 0 and 50 active), N = 1000, with a nonlinear delayed
  // term, so that several iterations run (each with rollouts, backward passes, line searches).
  ModelSpec spec;
  spec.kind = ModelSpec::Kind::kDiscrete;
  spec.states = {"x", "v"};
  spec.controls = {"u"};
  spec.parameters = {{"a", 0.3}};
  spec.equations = {{"x", "x + 0.02*v"}, {"v", "0.98*v - a*0.02*sin(lag(x, 50)) + 0.02*u"}};
  const auto model = expr::CompileModel(spec);
  REQUIRE(model->num_delays() == 50);
  REQUIRE(model->active_blocks() == std::vector<int>{0, 50});
  const int k = 50;
  Problem problem;
  problem.dynamics = model;
  problem.stage_cost =
      std::make_shared<QuadraticWindowCost>(Matrix::Identity(2, 2), 0.1 * Matrix::Identity(1, 1),
                                            Vector::Zero(2), CostWindow::kCurrent, k);
  problem.terminal_cost = std::make_shared<QuadraticWindowCost>(
      10 * Matrix::Identity(2, 2), Matrix(0, 0), Vector::Zero(2), CostWindow::kCurrent, k);
  problem.horizon = 1000;
  problem.time_step = 0.02;
  Vector x0(2);
  x0 << 1.0, 0.0;
  problem.initial_history = x0.replicate(1, k + 1);
  std::array<long, 256> seen{};
  int calls = 0;
  Solver solver(problem, SolverOptions{});
  const Solver::IterationCallback callback = [&](const IterationRecord&) {
    if (calls < static_cast<int>(seen.size())) seen[calls++] = g_allocations.load();
  };
  const SolveSummary summary = solver.Solve(Matrix::Zero(1, problem.horizon), callback);
  const long after = g_allocations.load();
  INFO(summary.Message());
  CHECK(summary.status == SolverStatus::kConverged);
  REQUIRE(calls >= 3);
  // From the initial rollout's callback on, as test_no_allocation.
  for (int i = 1; i < calls; ++i) CHECK(seen[i] == seen[0]);
  CHECK(after == seen[calls - 1]);
}

}  // namespace
}  // namespace test
}  // namespace ddpd
