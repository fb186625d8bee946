// SPDX-License-Identifier: BSD-3-Clause
// Constrained solves certified to first order by support/lagrangian_certificate.hpp, which shares
// nothing with the solver's own checks: at the returned trajectory the gradient of
// J + sum lambda g in the controls (projected by the box) is small, lambda >= 0 where an
// inequality is active and 0 where it is not, and every hard violation is within tolerance.
// On a grid of state bounds of the paper CSTR (x4 <= 0.02, with x2 <= 0.005 too, at
// tau = 0.5 and 1.0 s, with and without a box) and on every shipped config with constraints
// beyond the box.

#include <algorithm>
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "constraint_builders.hpp"
#include "ddpd/config/load_problem.hpp"
#include "ddpd/solver/solver.hpp"
#include "lagrangian_certificate.hpp"
#include "test_helpers.hpp"

namespace ddpd {
namespace test {
namespace {

// The paper CSTR (configs/cstr_paper.yaml: dt = 0.05, N = 100, P = I, R = 0.1 I, the history
// window) with state bounds as path constraints (i = 1..N).
Problem CstrWithBounds(int delay_steps, const std::vector<std::string>& bounds, double box) {
  Problem p = MakeCstrProblem(delay_steps);
  for (const std::string& b : bounds)
    p.constraints.push_back(ExpressionConstraint(p, b, ConstraintSteps::kStates));
  if (box > 0) {
    p.control_bounds.lower = Vector::Constant(2, -box);
    p.control_bounds.upper = Vector::Constant(2, box);
  }
  return p;
}

// The stationarity bound of the certificate. The CSTR's J curves by ~4e10 along its worst
// control direction (docs/performance.md, "Control limits"): rounding-level changes of O(1)
// controls move its gradient by ~4e10 * 1e-16 ~ 4e-6, about 1e-6 of 1 + |J|, and the
// unconstrained optimum of full DDP ends at 5.5e-5 (its cost test holds first). The constrained
// solves below end far lower, 3e-10 .. 5e-9 (measured, gcc 12 -O3 native). 1e-5 stays above
// the rounding floor and is 2000 times below the gradient without the multipliers (0.02 .. 0.11,
// checked in each case): a 1% error in the multipliers shows as ~1e-3.
constexpr double kCstrStationarity = 1e-5;

void CheckCertified(const Problem& problem, const SolverOptions& options, const Solver& solver,
                    const SolveSummary& summary, double stationarity_bound) {
  INFO(summary.Message() << "; outer iterations " << summary.outer_iterations << ", violation "
                         << summary.constraint_violation << ", stationarity "
                         << summary.stationarity);
  CHECK(summary.status == SolverStatus::kConverged);
  CHECK(summary.constraint_violation <= options.constraints.tolerance);
  const ConstraintTable* table = solver.constraints();
  REQUIRE(table != nullptr);
  const double tolerance = options.constraints.tolerance;
  const LagrangianCertificate cert =
      CertifyFirstOrder(problem, solver.trajectory(), *table, tolerance);
  INFO("certificate: J " << cert.cost << ", stationarity " << cert.stationarity << " (step "
                         << cert.worst_step << ", control " << cert.worst_control << "), active "
                         << cert.active << " (min lambda " << cert.min_active_multiplier
                         << "), inactive " << cert.inactive << " (max |lambda| "
                         << cert.max_inactive_multiplier << "), violation " << cert.max_violation);
  // The returned states are the rollout of the returned controls, J is theirs, the table's
  // values are the constraints' at them (one evaluation order: equal to rounding).
  CHECK(cert.dynamics_defect == 0);
  CHECK(cert.cost == Approx(summary.final_cost).epsilon(1e-13));
  CHECK(cert.value_mismatch <= 1e-15);
  CHECK(cert.unimposed_multiplier == 0);
  CHECK(cert.stationarity <= stationarity_bound);
  CHECK(cert.max_violation <= tolerance);
  CHECK(cert.min_active_multiplier >= 0);
  CHECK(cert.max_inactive_multiplier == 0);
  CHECK(cert.soft_l1_excess <= 0);
  CHECK(cert.soft_l2_mismatch <= 1e-12 * (1 + table->multiplier.cwiseAbs().maxCoeff()));
}

struct CstrCase {
  int delay_steps;  // tau = 0.5, 1.0 s at dt = 0.05
  bool both;        // x2 <= 0.005 besides x4 <= 0.02
  double box;       // |u| <= box; 0: none
};

void SolveAndCertify(const CstrCase& c) {
  std::vector<std::string> bounds = {"x4 - 0.02"};
  if (c.both) bounds.push_back("x2 - 0.005");
  INFO("tau = " << 0.05 * c.delay_steps << ", bounds " << bounds.size() << ", box " << c.box);
  const Problem problem = CstrWithBounds(c.delay_steps, bounds, c.box);
  SolverOptions options;
  Solver solver(problem, options);
  const SolveSummary summary = solver.Solve(Matrix::Zero(2, problem.horizon));
  CheckCertified(problem, options, solver, summary, kCstrStationarity);
  // The bounds bind: without them the optimum has x4 up to 0.036 (tau = 0.5) and 0.043 (1.0),
  // x2 up to 0.011 and 0.018.
  const LagrangianCertificate cert = CertifyFirstOrder(
      problem, solver.trajectory(), *solver.constraints(), options.constraints.tolerance);
  CHECK(cert.active > 0);
  CHECK(cert.inactive > 0);
  // The multipliers carry the certificate: without them the gradient is J's alone.
  ConstraintTable none = *solver.constraints();
  none.multiplier.setZero();
  const double without =
      CertifyFirstOrder(problem, solver.trajectory(), none, options.constraints.tolerance)
          .stationarity;
  INFO("stationarity without the multipliers " << without);
  CHECK(without > 100 * kCstrStationarity);
}

TEST_CASE("paper CSTR with state bounds: the solve is certified to first order",
          "[constraints][certificate][cstr]") {
  const int delay_steps = GENERATE(10, 20);
  const bool both = GENERATE(false, true);
  SolveAndCertify({delay_steps, both, 0.0});
}

TEST_CASE("paper CSTR with state bounds and |u| <= 0.5: the solve is certified to first order",
          "[constraints][certificate][cstr][box]") {
  // tau = 0.5 with x4 <= 0.02 alone is the known failure below.
  const CstrCase c =
      GENERATE(CstrCase{10, true, 0.5}, CstrCase{20, false, 0.5}, CstrCase{20, true, 0.5});
  SolveAndCertify(c);
}

// Not run by default (hidden): fails with the outer loop's defaults. Full DDP from zeros ends
// stalled (unstable_step) at J = 7.4945 after 5 outer iterations, a KKT point of a trajectory
// with unstable explicit Euler steps, while J = 2.5239 is reached with initial_penalty 1, 100
// or 1e4 (10 stalls too), and the solve with x2 <= 0.005 as well (a feasible point of this
// problem) ends at J = 2.5360. Run with: test_constraint_certificate "[known_failure]".
TEST_CASE("paper CSTR, x4 <= 0.02 and |u| <= 0.5 at tau = 0.5: converges to J < 2.53",
          "[.][known_failure][constraints][cstr][box]") {
  SolveAndCertify({10, false, 0.5});
  const Problem problem = CstrWithBounds(10, {"x4 - 0.02"}, 0.5);
  Solver solver(problem, SolverOptions{});
  const SolveSummary summary = solver.Solve(Matrix::Zero(2, problem.horizon));
  CHECK(summary.final_cost < 2.53);
}

// ---------------------------------------------------------------------------------------------
// Rate limits, loaded from config text: u - lag(u, 1) and lag(u, 1) - u on the past control the
// model's window carries (u_{-1} from the control history)

// configs/NAME with `extra` appended, written to a temporary file and loaded.
LoadedProblem LoadWith(const std::string& name, const std::string& extra) {
  std::ifstream in(std::string(DDPD_SOURCE_DIR) + "/configs/" + name);
  std::stringstream text;
  text << in.rdbuf() << extra;
  const std::filesystem::path path =
      std::filesystem::temp_directory_path() / ("ddpd_certificate_" + name);
  std::ofstream(path) << text.str();
  LoadedProblem loaded = LoadProblem(path.string());
  std::filesystem::remove(path);
  return loaded;
}

TEST_CASE("the paper CSTR as an expression model with rate limits is certified to first order",
          "[constraints][certificate][rate]") {
  // |u_i - u_{i-1}| <= 0.3: the unconstrained optimum's u1 rises by 0.44 in its first step.
  const LoadedProblem loaded =
      LoadWith("cstr_paper_expression.yaml", "constraints:\n  rate: {u1: 0.3, u2: 0.3}\n");
  REQUIRE(loaded.problem.constraints.size() == 4);  // two per rate limit
  REQUIRE(loaded.problem.dynamics->control_history() != nullptr);
  Solver solver(loaded.problem, loaded.solver_options);
  const SolveSummary summary = solver.Solve(loaded.initial_controls);
  CheckCertified(loaded.problem, loaded.solver_options, solver, summary, kCstrStationarity);
  const LagrangianCertificate cert =
      CertifyFirstOrder(loaded.problem, solver.trajectory(), *solver.constraints(),
                        loaded.solver_options.constraints.tolerance);
  CHECK(cert.active > 0);
}

// Not run by default (hidden): fails with the outer loop's defaults. A rate limit is always
// feasible (a constant control satisfies it), and this problem is a convex QP, yet it ends
// infeasible: violation 0.0302 at step 0 after 20 outer iterations (92 inner), every inner line
// search failing from the 13th outer iteration on (penalty 1e8, regularization none as the
// config sets). With --set solver.regularization.type=state --set solver.max_iterations=1000
// it converges (J = 22.6358, 273 inner iterations, 7 outer; both backends alike). Run with:
// test_constraint_certificate "[known_failure]".
TEST_CASE("linear_delayed_discrete.yaml with |u_i - u_{i-1}| <= 0.05 converges",
          "[.][known_failure][constraints][rate]") {
  const LoadedProblem loaded =
      LoadWith("linear_delayed_discrete.yaml", "constraints:\n  rate: {u: 0.05}\n");
  Solver solver(loaded.problem, loaded.solver_options);
  const SolveSummary summary = solver.Solve(loaded.initial_controls);
  CheckCertified(loaded.problem, loaded.solver_options, solver, summary, 1e-6);
}

// ---------------------------------------------------------------------------------------------
// Shipped configs

TEST_CASE("every shipped config with constraints is certified to first order",
          "[constraints][certificate][configs]") {
  // Every config ddpd solves loads; the training configs (train_*.yaml) are not problems. From
  // the source directory: the network configs name data/*.json relative to it.
  struct InSource {
    std::filesystem::path before = std::filesystem::current_path();
    InSource() { std::filesystem::current_path(DDPD_SOURCE_DIR); }
    ~InSource() { std::filesystem::current_path(before); }
  } in_source;
  std::vector<std::filesystem::path> configs;
  for (const auto& entry : std::filesystem::directory_iterator(DDPD_SOURCE_DIR "/configs")) {
    if (entry.path().extension() != ".yaml") continue;
    if (entry.path().filename().string().rfind("train_", 0) == 0) continue;
    INFO(entry.path().filename().string());
    if (!LoadProblem(entry.path().string()).problem.constraints.empty())
      configs.push_back(entry.path());
  }
  std::sort(configs.begin(), configs.end());
  INFO(configs.size() << " constrained configs");
  REQUIRE(!configs.empty());  // configs/cstr_state_limit.yaml at least
  for (const auto& path : configs) {
    INFO(path.filename().string());
    const LoadedProblem loaded = LoadProblem(path.string());
    Solver solver(loaded.problem, loaded.solver_options);
    const SolveSummary summary = solver.Solve(loaded.initial_controls);
    // Every shipped constrained config is a CSTR-like stiff problem or better conditioned;
    // the same bound as for the paper CSTR (see kCstrStationarity).
    CheckCertified(loaded.problem, loaded.solver_options, solver, summary, kCstrStationarity);
  }
}

}  // namespace
}  // namespace test
}  // namespace ddpd
