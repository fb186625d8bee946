// SPDX-License-Identifier: BSD-3-Clause
// The solver's workspace-size query (solver/workspace_size.hpp) against what its constructor
// allocates, and the solve memory estimate (config/memory_estimate.cpp) against the query.
//
// Construction is measured with the allocation counter (tests/malloc_counter.hpp: the bytes
// every allocation asks for, frees not subtracted, so temporaries count too). The model's own
// scratch (created three times: the backward pass, the Jacobians, the rollout workspace) is not
// in the query and is measured separately; the solver's fixed-size objects and temporaries are
// the slack.

#include <catch2/catch.hpp>

#include "cli_runner.hpp"
#include "ddpd/config/memory_estimate.hpp"
#include "ddpd/config/problem_config.hpp"
#include "ddpd/config/registry/problem_builder.hpp"
#include "ddpd/model/derivative_check.hpp"
#include "ddpd/solver/solver.hpp"
#include "ddpd/solver/workspace_size.hpp"
#include "malloc_counter.hpp"
#include "test_helpers.hpp"

using namespace ddpd;
using ddpd::test::MakeCstrProblem;

namespace {

constexpr double kPerBuffer = 64;  // an Eigen buffer's allocation overhead, at most

long long BytesOfScratch(const Problem& problem) {
  const long long before = g_allocated_bytes.load();
  auto scratch = problem.dynamics->CreateScratch();
  g_sink = scratch.get();
  return g_allocated_bytes.load() - before;
}

// Bytes the constructor asks for beyond the model's scratch.
double ConstructionBytes(const Problem& problem, const SolverOptions& options) {
  const long long scratch = BytesOfScratch(problem);
  const long long before = g_allocated_bytes.load();
  {
    Solver solver(problem, options);
    g_sink = &solver;
  }
  return static_cast<double>(g_allocated_bytes.load() - before - 3 * scratch);
}

void CheckQueryMatchesConstruction(const Problem& problem, const SolverOptions& options) {
  const WorkspaceSize query = SolverWorkspace(SolverDimensions::Of(problem), options);
  const double measured = ConstructionBytes(problem, options);
  INFO("query " << query.Bytes(0) << " bytes in " << query.buffers << " buffers, measured "
                << measured);
  CHECK(measured >= query.Bytes(0));
  // The fixed-size objects (the passes, the control steps, ...) and the temporary of Policy's
  // gains: a few KiB whatever the sizes, plus one s x m temporary.
  const SolverDimensions d = SolverDimensions::Of(problem);
  CHECK(measured <= query.Bytes(kPerBuffer) + 8 * d.window() * d.m + 8192);
}

}  // namespace

TEST_CASE("the workspace query counts what the solver's constructor allocates") {
  for (int delay : {0, 3, 20}) {
    for (int horizon : {10, 400}) {
      INFO("k = " << delay << ", N = " << horizon);
      Problem problem = MakeCstrProblem(delay, horizon);
      SolverOptions options;
      CheckQueryMatchesConstruction(problem, options);
      options.backend = Backend::kDense;
      CheckQueryMatchesConstruction(problem, options);
      problem.control_bounds.lower = Vector::Constant(2, -0.5);
      problem.control_bounds.upper = Vector::Constant(2, 0.5);
      CheckQueryMatchesConstruction(problem, options);
      options.backend = Backend::kStructured;
      CheckQueryMatchesConstruction(problem, options);
    }
  }
}

TEST_CASE("the solve memory estimate is the solver's query with the process and output terms") {
  // Two horizons of the paper CSTR: the estimate grows by the margin times the query's growth
  // and the initial controls and time column, so the solver's buffers enter it through the query
  // alone.
  auto config = io::LoadProblemConfig(cli::Config("cstr_paper.yaml"));
  const auto problem = io::BuildProblem(config);
  Problem longer = problem;
  longer.horizon = 10 * problem.horizon;
  for (Backend backend : {Backend::kStructured, Backend::kDense}) {
    config.solver.backend = backend;
    // 112: the estimate's per-buffer overhead (64-byte aligned Eigen blocks, memory_estimate.cpp).
    const double query = SolverWorkspace(SolverDimensions::Of(problem), config.solver).Bytes(112);
    const double longer_query =
        SolverWorkspace(SolverDimensions::Of(longer), config.solver).Bytes(112);
    // Beside the solver: the initial controls (m x N) and the outputs' time column (N + 1 + k).
    const double outside = 8.0 * (problem.control_dim() + 1) * (longer.horizon - problem.horizon);
    const double estimate = io::EstimateSolveMemory(config, problem).bytes;
    const double longer_estimate = io::EstimateSolveMemory(config, longer).bytes;
    CHECK(estimate > query);
    CHECK(longer_estimate - estimate ==
          Approx(1.25 * (longer_query - query + outside)).epsilon(1e-12));
  }
}

TEST_CASE("the check estimate counts the derivative check's dense Hessians before they exist") {
  // The CSTR with k = 2000: the cost's state Hessian over the window is 8004 x 8004, twice
  // (analytic and differenced), 1.0 GB; the dynamics' s x s with s = 2 n + m = 10 are small.
  auto config = io::LoadProblemConfig(cli::Config("cstr_paper.yaml"));
  const Problem problem = MakeCstrProblem(2000, 20);
  const double window = 4.0 * 2001;
  const double hessians = 2 * window * window * 8;
  CHECK(DerivativeCheckBytes(problem) >= hessians);
  CHECK(DerivativeCheckBytes(problem) <= 1.1 * hessians);
  const io::MemoryEstimate e = io::EstimateCheckMemory(config, problem);
  CHECK(e.bytes >= 1.25 * hessians);
  CHECK(e.what == "derivative check");
  CHECK_THAT(e.sizes, Catch::Contains("k = 2000"));
  // Refused under a smaller budget, with the sizes in the message.
  CHECK_THROWS_WITH(io::CheckMemoryBudget(e, "512M", 0, "c.yaml"),
                    Catch::Contains("this derivative check would need about") &&
                        Catch::Contains("more than the limit of 512 MiB (--max-memory)"));
  CHECK_NOTHROW(io::CheckMemoryBudget(e, "4G", 0, "c.yaml"));
}
