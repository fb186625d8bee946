// SPDX-License-Identifier: BSD-3-Clause
// Expression costs on the window through the binary: the shipped rate-penalty example solves and
// passes `ddpd check`, and the penalty does what it says; a velocity proxy on an expression model
// deepens the model's window to the cost's lag, `ddpd check` reports the coupled blocks, and the
// dense backend reaches the same J.

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "cli_runner.hpp"

namespace {

nlohmann::json ReadJson(const cli::fs::path& path) {
  return nlohmann::json::parse(cli::Read(path));
}

std::vector<std::string> Cells(const std::string& line) {
  std::vector<std::string> cells;
  std::istringstream in(line);
  for (std::string cell; std::getline(in, cell, ',');) cells.push_back(cell);
  return cells;
}

// The control column (the model names it u) of trajectory.csv (its last row, x_N, has none).
std::vector<double> Controls(const cli::fs::path& directory) {
  std::istringstream in(cli::Read(directory / "trajectory.csv"));
  std::string line;
  std::getline(in, line);
  const std::vector<std::string> header = Cells(line);
  const size_t column = std::find(header.begin(), header.end(), "u") - header.begin();
  std::vector<double> u;
  while (std::getline(in, line)) {
    const std::vector<std::string> cells = Cells(line);
    if (column < cells.size() && !cells[column].empty()) u.push_back(std::stod(cells[column]));
  }
  return u;
}

double LargestStep(const std::vector<double>& u) {  // from u_{-1} = 0
  double worst = std::abs(u.at(0));
  for (size_t i = 1; i < u.size(); ++i) worst = std::max(worst, std::abs(u[i] - u[i - 1]));
  return worst;
}

TEST_CASE("the rate-penalty example solves, passes ddpd check and smooths the control",
          "[cli][cost][lags]") {
  cli::TempDir tmp;
  const std::string config = cli::Config("linear_rate_penalty.yaml");
  REQUIRE(cli::Run("solve " + config + " -q -o " + (tmp.path / "rate").string()) == 0);
  const nlohmann::json result = ReadJson(tmp.path / "rate" / "result.json");
  CHECK(result["summary"]["status"] == "converged");
  CHECK(result["summary"]["final_cost"].get<double>() == Approx(10.5577856834963).epsilon(1e-10));
  // The same problem without the rate term jumps from rest (measured -8.26 at step 0); with it
  // no step moves u by more than 1.31.
  REQUIRE(cli::Run("solve " + config + " -q -o " + (tmp.path / "free").string() +
                   " --set 'cost.stage=x1^2 + 0.1*x2^2 + 0.01*u^2'") == 0);
  const double with = LargestStep(Controls(tmp.path / "rate"));
  const double without = LargestStep(Controls(tmp.path / "free"));
  INFO("largest control step: with the penalty " << with << ", without " << without);
  CHECK(with < 1.32);
  CHECK(without > 8.0);

  const cli::fs::path table = tmp.path / "check.txt";
  REQUIRE(std::system(
              (std::string(DDPD_BINARY) + " check " + config + " > " + table.string()).c_str()) ==
          0);
  CHECK(cli::Read(table).find("all 11 blocks agree") != std::string::npos);
}

TEST_CASE("a velocity proxy deepens an expression model's window; check covers the coupled blocks",
          "[cli][cost][lags]") {
  cli::TempDir tmp;
  const cli::fs::path config = tmp.path / "velocity.yaml";
  cli::Write(config, R"(model:
  type: discrete
  dt: 0.1
  states: [x1, x2]
  controls: [u]
  equations:
    x1: x1 + 0.1*x2
    x2: 0.95*x2 + 0.05*lag(x1, 1) + 0.1*u
initial_state: [1.0, 0.0]
horizon: 50
cost:
  type: expression
  stage: x1^2 + 0.01*u^2 + 0.1*((x1 - lag(x1, 3))/0.3)^2 + 0.2*u*lag(x1, 2)
  terminal: 10*x1^2 + ((x1 - lag(x1, 1))/0.1)^2
)");
  REQUIRE(cli::Run("solve " + config.string() + " -q -o " + (tmp.path / "s").string()) == 0);
  REQUIRE(cli::Run("solve " + config.string() + " -q -o " + (tmp.path / "d").string() +
                   " --set solver.backend=dense") == 0);
  const nlohmann::json structured = ReadJson(tmp.path / "s" / "result.json");
  const nlohmann::json dense = ReadJson(tmp.path / "d" / "result.json");
  // The model reads lag 1 only; the cost's lag(x1, 3) makes the window k = 3.
  CHECK(structured["problem"]["delay_steps"] == 3);
  CHECK(structured["summary"]["status"] == "converged");
  // Two summation orders of the same recursion (measured: 3.673837815694342 and ...341).
  const double js = structured["summary"]["final_cost"], jd = dense["summary"]["final_cost"];
  CHECK(std::abs(js - jd) <= 1e-12 * std::abs(js));

  const cli::fs::path table = tmp.path / "check.txt";
  REQUIRE(
      std::system((std::string(DDPD_BINARY) + " check " + config.string() + " > " + table.string())
                      .c_str()) == 0);
  const std::string text = cli::Read(table);
  for (const char* block : {"L_xx[0,3]", "L_ux[2]", "L_N,xx[0,1]"})
    CHECK(text.find(block) != std::string::npos);
  CHECK(text.find("all 14 blocks agree") != std::string::npos);
}

}  // namespace
