// SPDX-License-Identifier: BSD-3-Clause
// Control limits end to end: what solve writes with constraints.control, the one
// warning about clipped initial controls, and simulate saturating the closed-loop control.

#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

namespace fs = std::filesystem;

namespace {

const std::string kConfigs = std::string(DDPD_SOURCE_DIR) + "/configs/";

int Run(const std::string& args, const std::string& err = "/dev/null") {
  const int status =
      std::system((std::string(DDPD_BINARY) + " " + args + " >/dev/null 2>" + err).c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string Read(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

struct Dir {
  fs::path dir = fs::temp_directory_path() / ("ddpd_box_test_" + std::to_string(::getpid()));
  Dir() {
    fs::remove_all(dir);
    fs::create_directories(dir);
  }
  ~Dir() { fs::remove_all(dir); }
  std::string Out(const std::string& name) const { return (dir / name).string(); }
};

const std::string kBox = " --set 'constraints.control={lower: [-0.2, -1.0], upper: [1.0, 0.25]}'";
const double kLower[2] = {-0.2, -1.0}, kUpper[2] = {1.0, 0.25};

}  // namespace

TEST_CASE_METHOD(
    Dir, "solve with control bounds: controls inside the box, active_bounds, recorded config") {
  REQUIRE(Run("solve " + kConfigs + "cstr_paper.yaml -q --set solver.method=ilqr" + kBox + " -o " +
              Out("box")) == 0);
  const auto result = nlohmann::json::parse(Read(Out("box") + "/result.json"));
  const auto& summary = result["summary"];
  CHECK(summary["status"] == "converged");
  CHECK(summary["active_bounds"].get<int>() > 0);
  // The exact projected gradient over 1 + |J| (measured 9.2e-5; J curves by ~1e11 along it, see
  // docs/algorithm.md, "Stopping rules"): within what converged requires.
  CHECK(summary["kkt_residual"].get<double>() < 1e-2);
  int at_bound = 0;
  for (const auto& u : result["trajectory"]["u"])
    for (int c = 0; c < 2; ++c) {
      const double v = u[c].get<double>();  // shortest round-trip text: the exact double
      CHECK(v >= kLower[c]);
      CHECK(v <= kUpper[c]);
      at_bound += v == kLower[c] || v == kUpper[c];
    }
  CHECK(at_bound == summary["active_bounds"].get<int>());
  CHECK(result["config"]["constraints"]["control"]["lower"] == nlohmann::json({-0.2, -1.0}));

  // Without bounds, result.json has neither key (unconstrained output bytes are unchanged).
  REQUIRE(Run("solve " + kConfigs + "cstr_paper.yaml -q -o " + Out("free")) == 0);
  const auto free = nlohmann::json::parse(Read(Out("free") + "/result.json"));
  CHECK_FALSE(free["summary"].contains("active_bounds"));
  CHECK_FALSE(free["config"].contains("constraints"));

  // Infinite bounds are recorded as YAML's .inf words, never as a JSON infinity.
  REQUIRE(
      Run("solve " + kConfigs +
          "cstr_paper.yaml -q --set 'constraints.control={lower: -.inf, upper: [.inf, 0.3]}' -o " +
          Out("inf")) == 0);
  const auto inf = nlohmann::json::parse(Read(Out("inf") + "/result.json"));
  CHECK(inf["config"]["constraints"]["control"]["lower"] == nlohmann::json({"-.inf", "-.inf"}));
  CHECK(inf["config"]["constraints"]["control"]["upper"] == nlohmann::json({".inf", 0.3}));
}

TEST_CASE_METHOD(Dir, "initial controls outside the box: one warning with the count") {
  const std::string err = Out("stderr.txt");
  REQUIRE(Run("solve " + kConfigs +
                  "cstr_paper.yaml --set solver.max_iterations=1 --set 'initial_controls=[2, 0]'" +
                  kBox + " -o " + Out("clip"),
              err) == 5);  // written at the iteration limit
  const std::string text = Read(err);
  CHECK(
      text.find(
          "initial_controls: 100 of 200 initial control values lie outside constraints.control") !=
      std::string::npos);
}

TEST_CASE_METHOD(Dir,
                 "simulate saturates the closed-loop control at the bounds unless told not to") {
  REQUIRE(Run("solve " + kConfigs + "cstr_paper.yaml -q --set solver.method=ilqr" + kBox + " -o " +
              Out("box")) == 0);
  const std::string sim = "simulate " + kConfigs + "cstr_paper.yaml -q --policy " + Out("box") +
                          "/result.json --set simulation.samples=20 --set simulation.noise=0.05" +
                          kBox;
  REQUIRE(Run(sim + " -o " + Out("sat")) == 0);
  REQUIRE(Run(sim + " --set simulation.saturate=false -o " + Out("raw")) == 0);
  auto extremes = [](const std::string& csv, int& outside) {
    std::istringstream in(csv);
    std::string line;
    std::getline(in, line);  // sample,i,t,x1..x4,u1,u2
    outside = 0;
    int rows = 0;
    while (std::getline(in, line)) {
      std::vector<std::string> cells;
      std::stringstream row(line);
      for (std::string cell; std::getline(row, cell, ',');) cells.push_back(cell);
      if (cells.size() < 9 || cells[7].empty()) continue;
      ++rows;
      for (int c = 0; c < 2; ++c) {
        const double v = std::stod(cells[7 + c]);
        outside += v < kLower[c] || v > kUpper[c];
      }
    }
    return rows;
  };
  int outside_sat = 0, outside_raw = 0;
  CHECK(extremes(Read(Out("sat") + "/samples.csv"), outside_sat) > 0);
  CHECK(extremes(Read(Out("raw") + "/samples.csv"), outside_raw) > 0);
  CHECK(outside_sat == 0);
  CHECK(outside_raw > 0);  // the feedback on noise pushes clamped controls past their limits
  const auto summary = nlohmann::json::parse(Read(Out("sat") + "/summary.json"));
  CHECK(summary["saturate"] == true);
}
