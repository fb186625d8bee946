// SPDX-License-Identifier: BSD-3-Clause
// What `ddpd solve` says about its result: not "converged" where the result cannot be trusted,
// warnings for unstable explicit Euler steps, the written gains without the last pass's
// regularisation, exit 5 for a written result that did not converge, and the regularisation
// factors that would never end a solve refused. DDPD_TEST_BINARY=PATH runs these against another
// binary (e.g. an earlier build, to see them fail there).

#include <sys/wait.h>

#include <Eigen/Cholesky>
#include <catch2/catch.hpp>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <string>

#include "cli_runner.hpp"
#include "ddpd/config/problem_config.hpp"
#include "ddpd/config/registry/problem_builder.hpp"

namespace {

using ddpd::Matrix;
using ddpd::Vector;
using nlohmann::json;

std::string Binary() {
  const char* other = std::getenv("DDPD_TEST_BINARY");
  return other && *other ? other : DDPD_BINARY;
}

// `ddpd ARGS` with stderr to stderr_file, stopped after 60 s (a hang is a failure, not a stuck
// suite); the exit code, 124 on the time limit.
int Run(const std::string& args, const std::string& stderr_file) {
  const std::string command =
      "timeout 60 " + Binary() + " " + args + " >/dev/null 2>'" + stderr_file + "'";
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

json ReadResult(const cli::fs::path& dir) { return json::parse(cli::Read(dir / "result.json")); }

TEST_CASE("solve: a minimum through an unstable Euler step is not reported as converged",
          "[cli][honest]") {
  // The paper CSTR with |u| <= 0.3: the solve ends at J = 11.918 (the certified optimum is
  // 2.594941), through a thermal runaway where explicit Euler amplifies a mode ~12-fold per step;
  // a change of 1e-6 in one control there raises J to 42.
  cli::TempDir tmp;
  const auto out = tmp.path / "out";
  const auto err = tmp.path / "stderr.txt";
  const int code = Run("solve " + cli::Config("cstr_paper.yaml") +
                           " -q --no-timings --set constraints.control.lower=-0.3"
                           " --set constraints.control.upper=0.3 -o '" +
                           out.string() + "'",
                       err.string());
  CHECK(code == 5);
  const json summary = ReadResult(out)["summary"];
  INFO(summary.dump());
  CHECK(summary["status"] != "converged");
  REQUIRE(summary.contains("warnings"));
  REQUIRE(summary["warnings"].is_array());
  bool unstable = false;
  for (const auto& w : summary["warnings"])
    unstable = unstable || w.get<std::string>().find("unstable explicit Euler step") == 0;
  CHECK(unstable);
  CHECK(cli::Read(err).find("unstable explicit Euler step") != std::string::npos);
}

// The exact gains of the linear-quadratic delayed problem: the Riccati recursion on the window
// w_i = (x_i, ..., x_{i-k}) with the shift dynamics, written here from the model's Jacobian and
// the costs' Hessians (constant: the problem is linear-quadratic), independently of the solver.
std::vector<Matrix> RiccatiGains(const ddpd::Problem& p) {
  const int n = p.state_dim(), m = p.control_dim(), k = p.num_delays(), s = (k + 1) * n;
  const auto& active = p.dynamics->active_blocks();
  const Matrix zeros = Matrix::Zero(n, k + 1 + p.horizon);
  const ddpd::WindowView w(zeros.data() + k * n, n, k);
  const Vector u = Vector::Zero(m);
  Matrix jac(n, p.dynamics->stacked_dim());
  p.dynamics->Jacobian(w, u, jac, nullptr);
  Matrix A = Matrix::Zero(s, s), B = Matrix::Zero(s, m);
  for (size_t a = 0; a < active.size(); ++a)
    A.block(0, active[a] * n, n, n) = jac.middleCols(a * n, n);
  for (int j = 1; j <= k; ++j) A.block(j * n, (j - 1) * n, n, n).setIdentity();
  B.topRows(n) = jac.rightCols(m);
  ddpd::CostDerivatives stage, terminal;
  stage.Resize(n, m, k + 1);
  terminal.Resize(n, 0, k + 1);
  p.stage_cost->Derivatives(w, u, stage, nullptr);
  p.terminal_cost->Derivatives(w, Vector(), terminal, nullptr);
  Matrix Q = Matrix::Zero(s, s), S = Matrix::Zero(s, s), N = Matrix::Zero(s, m);
  for (int j = 0; j <= k; ++j) {
    if (p.stage_cost->HasStateHessianBlock(j))
      Q.block(j * n, j * n, n, n) = stage.state_hessian.middleCols(j * n, n);
    if (p.terminal_cost->HasStateHessianBlock(j))
      S.block(j * n, j * n, n, n) = terminal.state_hessian.middleCols(j * n, n);
  }
  N.topRows(n) = stage.cross_hessian;
  std::vector<Matrix> gains(p.horizon);
  for (int i = p.horizon - 1; i >= 0; --i) {
    const Matrix H = stage.control_hessian + B.transpose() * S * B;
    const Matrix G = B.transpose() * S * A + N.transpose();
    gains[i] = -H.llt().solve(G);
    S = Q + A.transpose() * S * A + G.transpose() * gains[i];
    S = 0.5 * (S + S.transpose());
  }
  return gains;
}

TEST_CASE("solve: the written gains are the exact Riccati gains whatever the regularisation",
          "[cli][honest]") {
  // Before, they were the last backward pass's at its mu: 3.3e-4 off with type state.
  const std::string type = GENERATE("state", "control", "none");
  INFO("regularization.type " << type);
  const std::string set = " --set solver.regularization.type=" + type;
  const ddpd::Problem problem =
      ddpd::io::BuildProblem(ddpd::io::LoadProblemConfig(cli::Config("linear_delayed.yaml")));
  const std::vector<Matrix> exact = RiccatiGains(problem);
  cli::TempDir tmp;
  const auto out = tmp.path / "out";
  const auto err = tmp.path / "stderr.txt";
  const int code = Run("solve " + cli::Config("linear_delayed.yaml") + " -q --no-timings" + set +
                           " -o '" + out.string() + "' --format json",
                       err.string());
  REQUIRE(code == 0);
  const json result = ReadResult(out);
  CHECK(result["summary"]["policy_regularization"] == 0.0);
  const int n = problem.state_dim(), m = problem.control_dim(), k = problem.num_delays();
  double diff = 0, scale = 0;
  for (int i = 0; i < problem.horizon; ++i)
    for (int j = 0; j <= k; ++j)
      for (int r = 0; r < m; ++r)
        for (int c = 0; c < n; ++c) {
          const double written = result["policy"]["gains"][i][j][r][c].get<double>();
          diff = std::max(diff, std::abs(written - exact[i](r, j * n + c)));
          scale = std::max(scale, std::abs(exact[i](r, j * n + c)));
        }
  INFO("max |K - K_riccati| / max |K_riccati| = " << diff / scale << " (max |K| " << scale << ")");
  // Both are rounding-level evaluations of the same recursion over 50 steps with H well
  // conditioned (R = 0.01 plus a positive term): measured 1e-15..1e-14; 1e-9 keeps a margin of
  // 1e5, while a pass at mu = 1e-4 moves the gains by ~1e-4.
  CHECK(diff / scale < 1e-9);
}

TEST_CASE("solve: a written result that did not converge exits 5", "[cli][honest]") {
  cli::TempDir tmp;
  const auto err = tmp.path / "stderr.txt";
  // The paper's iLQR experiment ends at its 20 iterations.
  const auto limit = tmp.path / "limit";
  CHECK(Run("solve " + cli::Config("cstr_paper_ilqr_fixed.yaml") + " -q --no-timings -o '" +
                limit.string() + "'",
            err.string()) == 5);
  CHECK(ReadResult(limit)["summary"]["status"] == "iteration_limit");
  CHECK(cli::Read(err).find("iteration_limit") != std::string::npos);
  // iLQR with a line search stops where the cost stops changing, on a trajectory through an
  // unstable Euler step (its stationarity is 0.26 when the cost test first holds, 5.5e-3 after
  // three more steps that change J by 5e-13).
  const auto stalled = tmp.path / "stalled";
  CHECK(Run("solve " + cli::Config("cstr_paper.yaml") + " -q --no-timings -o '" + stalled.string() +
                "' --set solver.method=ilqr",
            err.string()) == 5);
  const json summary = ReadResult(stalled)["summary"];
  CHECK(summary["status"] == "stalled");
  CHECK(summary["termination_reason"] == "unstable_step");
  // A converged solve exits 0.
  const auto converged = tmp.path / "converged";
  CHECK(Run("solve " + cli::Config("cstr_paper.yaml") + " -q --no-timings -o '" +
                converged.string() + "'",
            err.string()) == 0);
  CHECK(ReadResult(converged)["summary"]["status"] == "converged");
}

TEST_CASE("solve: a regularisation factor too close to 1 is a config error", "[cli][honest]") {
  // 1 + 2^-52 passed "> 1" and the backward-pass restarts never ended.
  cli::TempDir tmp;
  const auto err = tmp.path / "stderr.txt";
  const int code = Run("solve " + cli::Config("cstr_paper.yaml") +
                           " -q --set solver.regularization.factor=1.0000000000000002 -o '" +
                           (tmp.path / "out").string() + "'",
                       err.string());
  CHECK(code == 2);
  CHECK(cli::Read(err).find("solver.regularization.factor") != std::string::npos);
}

}  // namespace

TEST_CASE("solve: an extremely ill-conditioned Q_uu is warned about, a mild one is not",
          "[cli][honest]") {
  // The shipped linear example with a second control that moves nothing: its Q_uu entry is its
  // weight alone, so cond(Q_uu) is about (0.01 + B'VB) / w. With w = 1e-14 that is about 2e12,
  // two orders above the warning's 1e10; with w = 1e-6 about 2e4, six orders below.
  const auto config = [](const std::string& weight) {
    return "model:\n  type: linear\n  dt: 0.1\n  A:\n    - [[1.0, 0.1], [0.0, 0.95]]\n"
           "    - [[0.0, 0.0], [0.05, 0.0]]\n  B: [[0.0, 0.0], [0.1, 0.0]]\n"
           "initial_state: [1.0, 0.0]\nhorizon: 50\ncost:\n  state_weight: [1.0, 0.1]\n"
           "  control_weight: [0.01, " +
           weight +
           "]\n  terminal_weight: [[10, 0], [0, 1]]\n  target: [0.0, 0.0]\n  window: current\n"
           "solver: {method: ddp, regularization: {type: none}}\n";
  };
  for (const auto& [weight, warned] : {std::pair{"1e-14", true}, std::pair{"1e-6", false}}) {
    INFO("second control's weight " << weight);
    cli::TempDir tmp;
    const auto cfg = tmp.path / "illc.yaml";
    cli::Write(cfg, config(weight));
    const auto out = tmp.path / "out";
    const auto err = tmp.path / "stderr.txt";
    CHECK(Run("solve '" + cfg.string() + "' -q -o '" + out.string() + "'", err.string()) == 0);
    const json summary = ReadResult(out)["summary"];
    INFO(summary.dump());
    REQUIRE(summary.contains("warnings"));
    const bool listed = summary["warnings"].dump().find("ill-conditioned") != std::string::npos;
    const bool printed = cli::Read(err).find("ill-conditioned") != std::string::npos;
    CHECK(listed == warned);
    CHECK(printed == warned);                 // on stderr even with -q
    CHECK(summary["status"] == "converged");  // a warning, not a verdict
  }
}

TEST_CASE(
    "solve: a long-horizon optimum whose exact gradient is rounding converges, with a warning",
    "[cli][honest]") {
  // The paper CSTR over N = 400 steps (20 s) is open-loop unstable about its target: the exact
  // gradient at its optimum is about 8e7 (stationarity 2.3e7, far above the tolerance 1e-2)
  // while the unregularised Newton step predicts a change of about 1e-30. The optimum is the
  // same J at N = 400 from either line-search strategy (docs/performance.md, 2.44339009243224);
  // it must be converged (exit 0) with the warning that says why the gradient is large.
  cli::TempDir tmp;
  const auto out = tmp.path / "out";
  const auto err = tmp.path / "stderr.txt";
  CHECK(Run("solve " + cli::Config("cstr_paper.yaml") + " -q --set horizon=400 -o '" +
                out.string() + "'",
            err.string()) == 0);
  const json summary = ReadResult(out)["summary"];
  INFO(summary.dump());
  CHECK(summary["status"] == "converged");
  CHECK(summary["stationarity"].get<double>() > 1e-2);  // honest: the number is reported as is
  CHECK(summary["final_cost"].get<double>() == Approx(2.44339009243224).epsilon(1e-12));
  CHECK(summary["warnings"].dump().find("Newton step predicts no decrease") != std::string::npos);
  CHECK(cli::Read(err).find("Newton step predicts no decrease") != std::string::npos);
}
