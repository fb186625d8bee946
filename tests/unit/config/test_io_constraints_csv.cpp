// SPDX-License-Identifier: BSD-3-Clause
// What the result writer makes of a constraint table (output/result_writer.hpp), independent of
// the solver that fills one: constraints.csv's rows and quoting, the active rule, result.json's
// constraints block and summary fields, iterations.csv's outer columns, and the file sets of
// --format json / csv.

#include <unistd.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "ddpd/config/problem_config.hpp"
#include "ddpd/config/registry/problem_builder.hpp"
#include "ddpd/output/result_writer.hpp"
#include "ddpd/solver/solver.hpp"

namespace ddpd::io {
namespace {

namespace fs = std::filesystem;

std::string Read(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

const char* kConfig =
    "model:\n  type: discrete\n  states: [h]\n  controls: [q]\n"
    "  equations:\n    h: \"0.9*h + 0.1*q\"\n"
    "horizon: 3\ninitial_state: [1]\n"
    "cost: {state_weight: 1, control_weight: 0.1, terminal_weight: 1}\n";

// A solved unconstrained problem, then two constraints attached for the writer only (it reads
// their names, types and steps; the functions are the solver's business).
struct Written {
  ProblemConfig config = ParseProblemConfig(kConfig, "tank.yaml");
  Problem problem = BuildProblem(config);
  SolveSummary summary;
  Trajectory trajectory;
  Policy policy;
  ConstraintTable table;
  fs::path dir = fs::temp_directory_path() / ("ddpd_constraints_csv_" + std::to_string(::getpid()));

  Written() {
    Solver solver(problem, config.solver);
    summary = solver.Solve(Matrix::Zero(1, 3));
    trajectory = solver.trajectory();
    policy = solver.policy();
    Constraint upper;
    upper.name = "h <= 0.5";
    upper.steps = ConstraintSteps::kStates;
    Constraint end;
    end.name = "min(h, 2) == \"1\"";  // a comma and quotes: one RFC 4180 field
    end.type = ConstraintType::kEquality;
    end.steps = ConstraintSteps::kTerminal;
    problem.constraints = {upper, end};
    config.solver.constraints.tolerance = 1e-3;
    const int N = problem.horizon;
    table.value = Matrix::Zero(N + 1, 2);
    table.multiplier = Matrix::Zero(N + 1, 2);
    table.imposed.setConstant(N + 1, 2, false);
    for (int i = 1; i <= N; ++i) table.imposed(i, 0) = true;
    table.imposed(N, 1) = true;
    // g = -0.25: inactive; -5e-4: within the tolerance of its bound, active; 0.125: violated.
    table.value.col(0) << 0, -0.25, -5e-4, 0.125;
    table.multiplier.col(0) << 0, 0, 0.5, 2;
    table.value(N, 1) = -0.0625;
    table.multiplier(N, 1) = -3;
    summary.constraint_violation = 0.125;
    summary.outer_iterations = 2;
    summary.worst_constraint = 0;
    summary.worst_constraint_step = 3;
    for (IterationRecord& r : summary.history) {
      r.outer_iteration = r.iteration == 0 ? 1 : 2;
      r.constraint_violation = 0.125;
      r.penalty = 100;
    }
    fs::remove_all(dir);
  }
  ~Written() { fs::remove_all(dir); }
  void Write(const std::string& format) const {
    fs::remove_all(dir);
    WriteSolveOutput({config, problem, summary, trajectory, policy, true, "test", &table},
                     dir.string(), format);
  }
};

TEST_CASE("constraints.csv: one row per imposed step, quoted names, active within tolerance",
          "[output][constraints]") {
  const Written w;
  w.Write("both");
  // Steps 1..3 of the path constraint, the terminal one at 3 after it; t = i dt (dt 1).
  CHECK(Lines(Read(w.dir / "constraints.csv")) ==
        std::vector<std::string>{"i,t,constraint,value,multiplier,active", "1,1,h <= 0.5,-0.25,0,0",
                                 "2,2,h <= 0.5,-5e-04,0.5,1", "3,3,h <= 0.5,0.125,2,1",
                                 "3,3,\"min(h, 2) == \"\"1\"\"\",-0.0625,-3,1"});
  CHECK(CountActiveConstraints(w.problem, w.table, 1e-3) == 3);
  CHECK_FALSE(ConstraintActive(w.problem, w.table, 1e-3, 0, 0));  // not imposed at i = 0

  const auto iterations = Lines(Read(w.dir / "iterations.csv"));
  CHECK(iterations.front() ==
        "iteration,cost,expected_reduction,actual_reduction,alpha,mu,step_norm,time_s,accepted,"
        "backward_passes,line_search_trials,outer,violation,penalty");
  CHECK(iterations[1].substr(iterations[1].size() - 12) == ",1,0.125,100");

  const auto result = nlohmann::json::parse(Read(w.dir / "result.json"));
  const auto& summary = result["summary"];
  CHECK(summary["constraint_violation"].get<double>() == 0.125);
  CHECK(summary["outer_iterations"].get<int>() == 2);
  CHECK(summary["worst_constraint"] == "h <= 0.5");
  CHECK(summary["worst_constraint_step"].get<int>() == 3);
  CHECK(summary["active_constraints"].get<int>() == 3);
  const auto& block = result["constraints"];
  CHECK(block["tolerance"].get<double>() == 1e-3);
  CHECK(block["active"].get<int>() == 3);
  REQUIRE(block["list"].size() == 2);
  const auto& path = block["list"][0];
  CHECK(path["name"] == "h <= 0.5");
  CHECK(path["type"] == "<=");
  CHECK(path["steps"] == "states");
  CHECK(path["soft"].is_null());
  CHECK(path["i"] == nlohmann::json({1, 2, 3}));
  CHECK(path["value"] == nlohmann::json({-0.25, -5e-4, 0.125}));
  CHECK(path["multiplier"] == nlohmann::json({0, 0.5, 2}));
  CHECK(path["active"] == nlohmann::json({false, true, true}));
  CHECK(block["list"][1]["type"] == "==");
  CHECK(block["list"][1]["steps"] == "terminal");
  CHECK(block["list"][1]["i"] == nlohmann::json({3}));
  CHECK(result["iterations"][0]["outer_iteration"].get<int>() == 1);
  CHECK(result["iterations"][0]["penalty"].get<double>() == 100);
}

TEST_CASE("constraints follow --format: csv writes the file, json the block",
          "[output][constraints]") {
  const Written w;
  w.Write("json");
  CHECK_FALSE(fs::exists(w.dir / "constraints.csv"));
  CHECK(nlohmann::json::parse(Read(w.dir / "result.json")).contains("constraints"));
  w.Write("csv");
  CHECK(fs::exists(w.dir / "constraints.csv"));
  CHECK_FALSE(fs::exists(w.dir / "result.json"));
  // A directory holding constraints.csv is a ddpd result: it is replaced, not refused.
  CHECK(CheckOutputDirectory(w.dir.string()).empty());
}

TEST_CASE("no constraints: no file, no block, no columns", "[output][constraints]") {
  Written w;
  w.problem.constraints.clear();
  w.Write("both");
  CHECK_FALSE(fs::exists(w.dir / "constraints.csv"));
  CHECK(Lines(Read(w.dir / "iterations.csv")).front().find("outer") == std::string::npos);
  const auto result = nlohmann::json::parse(Read(w.dir / "result.json"));
  CHECK_FALSE(result.contains("constraints"));
  CHECK_FALSE(result["summary"].contains("constraint_violation"));
  CHECK_FALSE(result["iterations"][0].contains("penalty"));
}

}  // namespace
}  // namespace ddpd::io
