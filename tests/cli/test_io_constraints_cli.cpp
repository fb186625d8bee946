// SPDX-License-Identifier: BSD-3-Clause
// Constraints end to end: what solve writes for a constrained problem (constraints.csv,
// result.json's summary fields and constraints block, iterations.csv's outer columns, the
// per-format file sets), an infeasible terminal constraint (exit 5, naming it), and the closed
// loop's violation in simulate and mpc, on the shipped shower with its anti-scald limit.

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>
#include <vector>

#include "cli_runner.hpp"

namespace fs = std::filesystem;

namespace {

const std::string kShower = cli::Config("shower_temperature_limit.yaml");
// solver.constraints.tolerance's default (options.hpp): the largest violation accepted.
constexpr double kTolerance = 1e-6;

std::string FirstLine(const std::string& text) { return text.substr(0, text.find('\n')); }

// The rows of a CSV without quoted fields (every field the shower's files hold), header first.
std::vector<std::vector<std::string>> Rows(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) {
    std::vector<std::string> fields;
    std::istringstream cells(line);
    for (std::string cell; std::getline(cells, cell, ',');) fields.push_back(cell);
    if (!line.empty() && line.back() == ',') fields.emplace_back();
    rows.push_back(fields);
  }
  return rows;
}

int Column(const std::vector<std::string>& header, const std::string& name) {
  const auto at = std::find(header.begin(), header.end(), name);
  REQUIRE(at != header.end());
  return static_cast<int>(at - header.begin());
}

}  // namespace

TEST_CASE("solve with a state limit: constraints.csv, summary fields, iterations columns") {
  cli::TempDir tmp;
  const fs::path out = tmp.path / "shower";
  const std::string err = (tmp.path / "err.txt").string();
  REQUIRE(cli::Run("solve " + kShower + " --no-timings -o " + out.string(), err) == 0);
  const std::string log = cli::Read(err);
  // One info line on the constraints after the solve.
  CHECK(log.find("constraints: violation ") != std::string::npos);
  CHECK(log.find("outer iteration") != std::string::npos);
  // The progress table has the outer, violation and rho columns.
  CHECK(log.find("outer  violation       rho") != std::string::npos);

  const auto result = nlohmann::json::parse(cli::Read(out / "result.json"));
  const auto& summary = result["summary"];
  CHECK(summary["status"] == "converged");
  CHECK(summary["constraint_violation"].get<double>() <= kTolerance);
  CHECK(summary["outer_iterations"].get<int>() >= 1);
  CHECK(summary.contains("worst_constraint"));
  CHECK(summary.contains("worst_constraint_step"));
  const int active = summary["active_constraints"].get<int>();
  CHECK(active > 0);

  // The trajectory stays at or below the hard limit.
  double hottest = -1e300;
  for (const auto& x : result["trajectory"]["x"]) hottest = std::max(hottest, x[1].get<double>());
  CHECK(hottest <= 45 + kTolerance);
  // The dial asks for 48 degC: the limit binds (the optimum runs along it).
  CHECK(hottest >= 45 - 1e-3);

  // constraints.csv: one row per step and imposed constraint (both are path constraints on the
  // states: i = 1..N), in the config's order.
  const auto rows = Rows(cli::Read(out / "constraints.csv"));
  REQUIRE(!rows.empty());
  CHECK(FirstLine(cli::Read(out / "constraints.csv")) == "i,t,constraint,value,multiplier,active");
  const int N = result["problem"]["horizon"].get<int>();
  REQUIRE(static_cast<int>(rows.size()) == 1 + 2 * N);
  int active_rows = 0, hard_active = 0;
  for (size_t r = 1; r < rows.size(); ++r) {
    const auto& row = rows[r];
    REQUIRE(row.size() == 6);
    CHECK(std::stoi(row[0]) == 1 + static_cast<int>((r - 1) / 2));
    const double value = std::stod(row[3]), multiplier = std::stod(row[4]);
    const bool is_active = row[5] == "1";
    CHECK((row[5] == "0" || row[5] == "1"));
    // active: an inequality on its bound or beyond, within the tolerance (docs/outputs.md).
    CHECK(is_active == (value >= -kTolerance));
    active_rows += is_active;
    if (r % 2 == 1) {  // the hard one
      CHECK(row[2] == "Tm <= 45");
      CHECK(value <= kTolerance);
      CHECK(multiplier >= 0);
      hard_active += is_active;
      if (is_active) CHECK(multiplier > 0);
    } else {
      CHECK(row[2] == "Tm - 44 <= 0");
      // The soft l2 constraint's multiplier is its penalty's slope 2 w max(0, g), w = 1.
      CHECK(multiplier == Approx(2 * std::max(0.0, value)).margin(1e-12));
    }
  }
  CHECK(active_rows == active);
  CHECK(hard_active > 0);

  // result.json's constraints block holds the same rows.
  const auto& block = result["constraints"];
  CHECK(block["tolerance"].get<double>() == kTolerance);
  CHECK(block["active"].get<int>() == active);
  REQUIRE(block["list"].size() == 2);
  CHECK(block["list"][0]["name"] == "Tm <= 45");
  CHECK(block["list"][0]["type"] == "<=");
  CHECK(block["list"][0]["soft"].is_null());
  CHECK(block["list"][1]["soft"] == nlohmann::json({{"weight", 1.0}, {"penalty", "l2"}}));
  CHECK(block["list"][0]["i"].size() == static_cast<size_t>(N));
  CHECK(block["list"][0]["value"][0].get<double>() == std::stod(rows[1][3]));

  // iterations.csv: the outer columns, one per record; the last outer iteration is the count.
  const auto iterations = Rows(cli::Read(out / "iterations.csv"));
  const auto& header = iterations.front();
  const int outer = Column(header, "outer"), violation = Column(header, "violation");
  Column(header, "penalty");
  CHECK(header.back() == "penalty");
  CHECK(std::stoi(iterations.back()[outer]) == summary["outer_iterations"].get<int>());
  CHECK(std::stod(iterations.back()[violation]) == summary["constraint_violation"].get<double>());
  CHECK(result["iterations"].back().contains("penalty"));

  // --format json: no constraints.csv, the block in result.json; csv: the file, no result.json.
  const fs::path json_only = tmp.path / "json", csv_only = tmp.path / "csv";
  REQUIRE(cli::Run("solve " + kShower + " -q --format json -o " + json_only.string()) == 0);
  CHECK_FALSE(fs::exists(json_only / "constraints.csv"));
  CHECK(nlohmann::json::parse(cli::Read(json_only / "result.json")).contains("constraints"));
  REQUIRE(cli::Run("solve " + kShower + " -q --format csv -o " + csv_only.string()) == 0);
  CHECK(fs::exists(csv_only / "constraints.csv"));
  CHECK_FALSE(fs::exists(csv_only / "result.json"));
  // constraints.csv is a ddpd file: a rerun replaces the directory (its manifest names it).
  CHECK(cli::Read(csv_only / ".ddpd-manifest").find("constraints.csv") != std::string::npos);
  REQUIRE(cli::Run("solve " + kShower + " -q --format csv -o " + csv_only.string()) == 0);
}

TEST_CASE("solve without constraints: no constraints.csv, no outer columns, no summary fields") {
  cli::TempDir tmp;
  const fs::path out = tmp.path / "plain";
  REQUIRE(cli::Run("solve " + cli::Config("fopdt_deadtime.yaml") + " -q -o " + out.string()) == 0);
  CHECK_FALSE(fs::exists(out / "constraints.csv"));
  CHECK(FirstLine(cli::Read(out / "iterations.csv")).find("outer") == std::string::npos);
  const auto result = nlohmann::json::parse(cli::Read(out / "result.json"));
  CHECK_FALSE(result["summary"].contains("constraint_violation"));
  CHECK_FALSE(result["summary"].contains("outer_iterations"));
  CHECK_FALSE(result.contains("constraints"));
  CHECK_FALSE(result["iterations"][0].contains("penalty"));
}

TEST_CASE("an unreachable terminal constraint: infeasible, written, exit 5 naming it") {
  cli::TempDir tmp;
  // x' = u with |u| <= 1 for 1 s reaches |x| <= 1: x == 5 at the end cannot hold.
  cli::Write(tmp.path / "far.yaml", R"(model:
  type: ode
  dt: 0.1
  states: [x1]
  controls: [u1]
  equations:
    x1: u1
initial_state: [0.0]
horizon: 10
cost:
  type: expression
  stage: u1^2
  terminal: 0
constraints:
  control: {lower: [-1], upper: [1]}
  terminal:
    - x1 == 5
solver:
  constraints: {max_outer: 3}
)");
  const fs::path out = tmp.path / "far";
  const std::string err = (tmp.path / "err.txt").string();
  CHECK(cli::Run("solve " + (tmp.path / "far.yaml").string() + " -q -o " + out.string(), err) == 5);
  const std::string log = cli::Read(err);
  CHECK(log.find("infeasible: constraint 'x1 == 5' is violated by ") != std::string::npos);
  CHECK(log.find("at step 10") != std::string::npos);
  const auto result = nlohmann::json::parse(cli::Read(out / "result.json"));
  const auto& summary = result["summary"];
  CHECK(summary["status"] == "infeasible");
  CHECK(summary["worst_constraint"] == "x1 == 5");
  CHECK(summary["worst_constraint_step"].get<int>() == 10);
  CHECK(summary["outer_iterations"].get<int>() <= 3);
  // The closest the box allows is x1 = 1 at the end: the violation is at least 4.
  CHECK(summary["constraint_violation"].get<double>() >= 4 - 1e-9);
  const auto rows = Rows(cli::Read(out / "constraints.csv"));
  REQUIRE(rows.size() == 2);  // the terminal constraint at i = N only
  CHECK(rows[1][0] == "10");
  CHECK(rows[1][2] == "x1 == 5");
  CHECK(rows[1][5] == "1");  // an equality is always active

  // sweep: the same message per value, and the value's constraints.csv; 6 s reach x1 = 5.
  const fs::path sweep = tmp.path / "sweep";
  const std::string sweep_err = (tmp.path / "sweep_err.txt").string();
  CHECK(cli::Run("sweep " + (tmp.path / "far.yaml").string() +
                     " -q --no-timings --param horizon --values 10,60 -o " + sweep.string(),
                 sweep_err) == 5);
  CHECK(cli::Read(sweep_err).find("horizon_10: infeasible: constraint 'x1 == 5'") !=
        std::string::npos);
  const auto table = Rows(cli::Read(sweep / "sweep.csv"));
  REQUIRE(table.size() == 3);
  CHECK(table[1][1] == "infeasible");
  CHECK(table[2][1] == "converged");
  const auto reached = Rows(cli::Read(sweep / "horizon_60" / "constraints.csv"));
  REQUIRE(reached.size() == 2);
  CHECK(std::abs(std::stod(reached[1][3])) <= kTolerance);
}

TEST_CASE("simulate and mpc report the closed loop's constraint violation") {
  cli::TempDir tmp;
  const fs::path solved = tmp.path / "shower", sim = tmp.path / "sim", mpc = tmp.path / "mpc";
  REQUIRE(cli::Run("solve " + kShower + " -q -o " + solved.string()) == 0);
  const auto result = nlohmann::json::parse(cli::Read(solved / "result.json"));
  const double solved_violation = result["summary"]["constraint_violation"].get<double>();

  // Without noise the closed loop is the nominal trajectory: its violation is the solve's.
  REQUIRE(cli::Run("simulate " + kShower + " --policy " + (solved / "result.json").string() +
                   " -q --set simulation.samples=2 --set simulation.noise=0 -o " + sim.string()) ==
          0);
  const auto summary = nlohmann::json::parse(cli::Read(sim / "summary.json"));
  const auto& v = summary["constraint_violation"];
  CHECK(v["max"].get<double>() == Approx(solved_violation).margin(1e-9));
  CHECK(v["max"].get<double>() <= kTolerance);
  CHECK(v["violated_samples"].get<int>() == 0);
  CHECK(v["per_sample"].size() == 2);
  const auto samples = Rows(cli::Read(sim / "samples.csv"));
  CHECK(samples.front().back() == "violation");
  for (size_t r = 1; r < samples.size(); ++r) CHECK(std::stod(samples[r].back()) <= kTolerance);

  // With noise some sample may cross the limit: the violation is reported either way.
  REQUIRE(cli::Run("simulate " + kShower + " --policy " + (solved / "result.json").string() +
                   " -q --set simulation.samples=4 --set simulation.noise=0.05 -o " +
                   (tmp.path / "noisy").string()) == 0);
  const auto noisy = nlohmann::json::parse(cli::Read(tmp.path / "noisy" / "summary.json"));
  CHECK(noisy["constraint_violation"]["max"].get<double>() > kTolerance);

  // mpc re-solves with the constraints: the noiseless closed loop keeps Tm <= 45.
  REQUIRE(cli::Run("mpc " + kShower + " -q --no-timings -o " + mpc.string()) == 0);
  const auto m = nlohmann::json::parse(cli::Read(mpc / "summary.json"));
  CHECK(m["constraint_violation"]["max"].get<double>() <= 1e-4);
  const auto closed = Rows(cli::Read(mpc / "samples.csv"));
  const int tm = Column(closed.front(), "Tm");
  double hottest = -1e300;
  for (size_t r = 1; r < closed.size(); ++r) hottest = std::max(hottest, std::stod(closed[r][tm]));
  CHECK(hottest <= 45 + 1e-4);
  CHECK(hottest >= 44.9);  // the limit binds in closed loop too
}

TEST_CASE("a constraint that is not finite on the initial rollout is named, nothing written") {
  cli::TempDir tmp;
  // x' = -1 from x = 0.55: x = -0.05 at step 6, where sqrt(x) is NaN although every state is
  // finite; the message must name the constraint and the step, not only the rollout.
  cli::Write(tmp.path / "nan.yaml", R"(model:
  type: ode
  dt: 0.1
  states: [x1]
  controls: [u1]
  equations:
    x1: u1 - 1
initial_state: [0.55]
horizon: 10
cost:
  type: expression
  stage: u1^2
  terminal: 0
constraints:
  path:
    - sqrt(x1) <= 2
)");
  const fs::path out = tmp.path / "nan";
  const std::string err = (tmp.path / "err.txt").string();
  CHECK(cli::Run("solve " + (tmp.path / "nan.yaml").string() + " -q -o " + out.string(), err) == 3);
  const std::string log = cli::Read(err);
  INFO(log);
  CHECK(log.find("constraint 'sqrt(x1) <= 2' is not finite at step 6") != std::string::npos);
  CHECK(!fs::exists(out));
}
