// SPDX-License-Identifier: BSD-3-Clause
// ddpd mpc on expression models end to end: a model that reads t sees the absolute time in
// every re-solve, and a model whose derivative is not finite is refused (exit 3, nothing
// written, the expression named) by mpc, solve and sweep alike.

#include <catch2/catch.hpp>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>
#include <vector>

#include "cli_runner.hpp"

namespace fs = std::filesystem;

namespace {

// configs/linear_delayed_discrete.yaml with the forcing term + 0.5*sin(2*t).
std::string TimeVaryingLinear(const cli::TempDir& tmp) {
  std::string text = cli::Read(cli::Config("linear_delayed_discrete.yaml"));
  const std::string from = "0.1*u\n";
  const auto at = text.find(from);
  REQUIRE(at != std::string::npos);
  text.replace(at, from.size(), "0.1*u + 0.5*sin(2*t)\n");
  const fs::path path = tmp.path / "linear_t.yaml";
  cli::Write(path, text);
  return path.string();
}

// The last column (u) of a CSV's rows, its empty cells skipped.
std::vector<double> LastColumn(const std::string& csv) {
  std::istringstream rows(csv);
  std::string line;
  std::getline(rows, line);  // header
  std::vector<double> values;
  while (std::getline(rows, line)) {
    const std::string cell = line.substr(line.rfind(',') + 1);
    if (!cell.empty()) values.push_back(std::stod(cell));
  }
  return values;
}

const std::string kPow = R"(model:
  type: discrete
  states: [x]
  controls: [u]
  equations:
    x: pow(x, x) + u
initial_state: [0.0]
horizon: 10
cost: {state_weight: 1, control_weight: 0.1, terminal_weight: 1}
mpc: {samples: 3, steps: 10, horizon: 10}
)";

}  // namespace

TEST_CASE("mpc model: noiseless shrinking MPC of a model that reads t is the open-loop optimum",
          "[mpc][time]") {
  cli::TempDir tmp;
  const std::string cfg = TimeVaryingLinear(tmp);
  const fs::path solved = tmp.path / "solve", mpc = tmp.path / "mpc";
  REQUIRE(cli::Run("solve " + cfg + " -q --no-timings -o " + solved.string()) == 0);
  REQUIRE(cli::Run("mpc " + cfg + " -q --no-timings -o " + mpc.string() +
                   " --set 'mpc={shrinking: true, samples: 1, noise: 0, max_iterations: 3}'") == 0);
  const double open_loop =
      nlohmann::json::parse(cli::Read(solved / "result.json"))["summary"]["final_cost"];
  const double closed_loop = nlohmann::json::parse(cli::Read(mpc / "summary.json"))["cost"]["mean"];
  // An LQ problem (linear equations, quadratic cost) that every re-solve solves exactly from
  // the tail of the optimum: J agrees to rounding (measured: the same double). With t
  // restarting at 0 in each re-solve the loop cost 11.26 against the optimum 5.76.
  CHECK(open_loop == Approx(5.762050686626).epsilon(1e-9));
  CHECK(std::abs(closed_loop - open_loop) <= 1e-8 * open_loop);
  // The applied controls are the plan's (u is the last column of both files; the trajectory's
  // row N has none): to 1e-8, the rounding of 50 re-solves (measured: identical text).
  const std::vector<double> planned = LastColumn(cli::Read(solved / "trajectory.csv"));
  const std::vector<double> applied = LastColumn(cli::Read(mpc / "samples.csv"));
  REQUIRE(planned.size() == 50);
  REQUIRE(applied.size() == 50);
  for (size_t i = 0; i < planned.size(); ++i) CHECK(std::abs(applied[i] - planned[i]) < 1e-8);
}

TEST_CASE("mpc model: a derivative that is not finite is refused, naming the expression",
          "[mpc][non_finite]") {
  // pow(x, x) = exp(x log x) is 1 at x = 0, its derivative x^x (log x + 1) is not finite there.
  // mpc wrote -nan controls with exit 0 and status converged; solve refused it as an I/O error
  // (exit 1: "refusing to write non-finite results").
  cli::TempDir tmp;
  const fs::path cfg = tmp.path / "pow.yaml";
  cli::Write(cfg, kPow);
  std::vector<std::string> messages;
  for (int threads : {1, 2}) {
    const fs::path out = tmp.path / ("mpc" + std::to_string(threads));
    const fs::path err = tmp.path / "err.txt";
    CHECK(cli::Run("mpc " + cfg.string() + " -q -o " + out.string() +
                       " --set mpc.threads=" + std::to_string(threads),
                   err.string()) == 3);
    CHECK_FALSE(fs::exists(out));  // nothing partial
    messages.push_back(cli::Read(err));
    CHECK(messages.back().find("pow(x, x) + u") != std::string::npos);
    CHECK(messages.back().find("derivative with respect to x is NaN at step 0") !=
          std::string::npos);
    CHECK(messages.back().find("nothing was written") != std::string::npos);
  }
  CHECK(messages[0] == messages[1]);  // the lowest sample, whatever the thread count
  const fs::path err = tmp.path / "solve.txt", out = tmp.path / "solve";
  CHECK(cli::Run("solve " + cfg.string() + " -q -o " + out.string(), err.string()) == 3);
  CHECK_FALSE(fs::exists(out));
  CHECK(cli::Read(err).find("model equation x: pow(x, x) + u") != std::string::npos);
  const fs::path sweep = tmp.path / "sweep", sweep_err = tmp.path / "sweep.txt";
  CHECK(cli::Run("sweep " + cfg.string() + " --param horizon --values 5,10 -q -o " + sweep.string(),
                 sweep_err.string()) == 3);
  CHECK(cli::Read(sweep_err).find("pow(x, x) + u") != std::string::npos);
  CHECK_FALSE(fs::exists(sweep / "horizon_5" / "result.json"));
}
