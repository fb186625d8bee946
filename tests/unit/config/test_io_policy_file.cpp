// SPDX-License-Identifier: BSD-3-Clause
// The policy in result.json (formats/policy_file.hpp) and the names of the outputs
// (formats/column_names.hpp):
// - a file of version 1 (written by ddpd before past controls were carried in the state, kept
//   in data/) still loads, gain for gain;
// - a model that carries past controls writes version 2: the model's own states in the
//   trajectory and state gains, the gains on past controls as their own blocks (result.json and
//   past_gains.csv), all named; reading it back gives the solver's policy over (x, p) bit for bit;
// - a controls CSV names the model's controls, and u1..um still reads.

#include <unistd.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "ddpd/config/config_error.hpp"
#include "ddpd/config/problem_config.hpp"
#include "ddpd/expr/expression_dynamics.hpp"
#include "ddpd/formats/column_names.hpp"
#include "ddpd/formats/controls_csv.hpp"
#include "ddpd/formats/policy_file.hpp"
#include "ddpd/models/quadratic_window_cost.hpp"
#include "ddpd/output/result_writer.hpp"
#include "ddpd/output/simulation_writer.hpp"
#include "ddpd/sim/monte_carlo.hpp"
#include "ddpd/solver/solver.hpp"

namespace ddpd::io {
namespace {

namespace fs = std::filesystem;

std::string Read(const fs::path& path) {
  std::ifstream in(path);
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

// A tank level h with dead time on its inflow q, carried in the state as (h, p), p = u_{i-1}:
//   h_{i+1} = 0.9 h_i + 0.2 q_{i-2} + 0.05 q_i,   p_{i+1} = q_i
// q_{i-2} is p at window lag 1 (k = 1). Made by hand, as an expression model with lag(q, 2)
// would be, so the outputs are tested apart from the expression engine.
class DeadTimeTank final : public DelayedDynamics {
 public:
  DeadTimeTank() { history_ = {1, {0}, {2}}; }
  int state_dim() const override { return 2; }
  int control_dim() const override { return 1; }
  int num_delays() const override { return 1; }
  const std::vector<int>& active_blocks() const override { return blocks_; }
  void Next(const WindowView& w, ConstVectorRef u, VectorRef next, ModelScratch*) const override {
    next[0] = 0.9 * w.block(0)[0] + 0.2 * w.block(1)[1] + 0.05 * u[0];
    next[1] = u[0];
  }
  // Columns (h^0, p^0, h^1, p^1, q).
  void Jacobian(const WindowView&, ConstVectorRef, MatrixRef jacobian,
                ModelScratch*) const override {
    jacobian.setZero();
    jacobian(0, 0) = 0.9;
    jacobian(0, 3) = 0.2;
    jacobian(0, 4) = 0.05;
    jacobian(1, 4) = 1.0;
  }
  void HessianContraction(const WindowView&, ConstVectorRef, ConstVectorRef, MatrixRef hessian,
                          ModelScratch*) const override {
    hessian.setZero();
  }
  const ControlHistory* control_history() const override { return &history_; }

 private:
  std::vector<int> blocks_{0, 1};
  ControlHistory history_;
};

// The config whose model fingerprint the result records (its own model is not solved here).
const char* kConfig =
    "model:\n  type: discrete\n  dt: 0.1\n  states: [h]\n  controls: [q]\n"
    "  equations:\n    h: \"0.9*h + 0.05*lag(h, 1) + 0.1*q\"\n"
    "horizon: 6\ninitial_state: [1]\n"
    "cost: {state_weight: 1, control_weight: 0.1, terminal_weight: 1}\n";

struct Solved {
  ProblemConfig config = ParseProblemConfig(kConfig, "tank.yaml");
  Problem problem;
  SolveSummary summary;
  Trajectory trajectory;
  Policy policy;
  Solved() {
    problem.dynamics = std::make_shared<DeadTimeTank>();
    Matrix weight = Matrix::Zero(2, 2);
    weight(0, 0) = 1.0;  // the level only: p is no state of the process
    problem.stage_cost = std::make_shared<QuadraticWindowCost>(
        weight, Matrix::Constant(1, 1, 0.1), Vector::Zero(2), CostWindow::kCurrent, 1);
    problem.terminal_cost = std::make_shared<QuadraticWindowCost>(
        weight, Matrix(0, 0), Vector::Zero(2), CostWindow::kCurrent, 1);
    problem.horizon = 6;
    problem.time_step = 0.1;
    problem.initial_history.resize(2, 2);
    problem.initial_history << 1.0, 0.5,  // h_0, h_{-1}
        0.3, -0.2;                        // p_0 = q_{-1}, p_{-1} = q_{-2}
    problem.state_names = {"h"};
    problem.control_names = {"q"};
    Solver solver(problem, config.solver);
    summary = solver.Solve(Matrix::Zero(1, 6));
    trajectory = solver.trajectory();
    policy = solver.policy();
  }
};

TEST_CASE("policy version 2: past-control gains as their own blocks, read back bit for bit",
          "[output][policy]") {
  const Solved s;
  REQUIRE(s.summary.status == SolverStatus::kConverged);
  const fs::path dir = fs::temp_directory_path() / ("ddpd_policy_v2_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  WriteSolveOutput({s.config, s.problem, s.summary, s.trajectory, s.policy, true, "test"},
                   dir.string(), "both");

  // The model's own state only, named; the controls in their own columns.
  const auto trajectory = Lines(Read(dir / "trajectory.csv"));
  CHECK(trajectory.front() == "i,t,h,q");
  CHECK(trajectory.size() == 8);  // header, i = 0..6
  CHECK(trajectory[7].substr(0, 6) == "6,0.6,");
  CHECK(Lines(Read(dir / "feedforward.csv")).front() == "i,q");
  const auto gains = Lines(Read(dir / "gains.csv"));
  CHECK(gains.front() == "i,j,row,col,value,control,state");
  CHECK(gains.size() == 1 + 6 * 2);  // N (k+1) m n_x entries
  CHECK(gains[1].substr(0, 8) == "0,0,1,1,");
  CHECK(gains[1].substr(gains[1].size() - 4) == ",q,h");
  const auto past = Lines(Read(dir / "past_gains.csv"));
  CHECK(past.front() == "i,lag,row,col,value,control,past_control");
  REQUIRE(past.size() == 1 + 6 * 2);  // N (k+1) m H entries, lags 1 and 2
  CHECK(past[2].substr(0, 8) == "0,2,1,1,");
  CHECK(past[2].substr(past[2].size() - 8) == ",q,q[-2]");

  const nlohmann::json result = nlohmann::json::parse(Read(dir / "result.json"));
  CHECK(result["problem"]["state_dim"] == 1);
  CHECK(result["problem"]["state_names"] == nlohmann::json({"h"}));
  CHECK(result["problem"]["control_names"] == nlohmann::json({"q"}));
  CHECK(result["trajectory"]["x"][0].size() == 1);
  CHECK(result["history"]["x"][0].size() == 1);
  const nlohmann::json& policy = result["policy"];
  CHECK(policy["version"] == kPolicyFormatVersion);
  CHECK(policy["gains"][0][0][0].size() == 1);
  CHECK(policy["past_control_gains"][0][1][0].size() == 1);
  CHECK(policy["past_controls"]["names"] == nlohmann::json({"q"}));
  CHECK(policy["past_controls"]["last_before_start"] == nlohmann::json({0.3}));

  const PolicyFile file = LoadPolicyFile((dir / "result.json").string());
  CHECK(file.version == 2);
  CHECK(file.past_controls == std::vector<int>{0});
  // The full state (h, p) again: the nominal p is q_{-1}, then the nominal controls.
  const Matrix nominal = s.trajectory.states.rightCols(7);
  REQUIRE(file.policy.nominal_states.rows() == 2);
  CHECK((file.policy.nominal_states.array() == nominal.array()).all());
  CHECK((file.policy.nominal_controls.array() == s.trajectory.controls.array()).all());
  REQUIRE(file.policy.gains.size() == 6);
  double largest_past_gain = 0;
  for (int i = 0; i < 6; ++i) {
    INFO("step " << i);
    REQUIRE(file.policy.gains[i].rows() == 1);
    REQUIRE(file.policy.gains[i].cols() == 4);
    CHECK((file.policy.gains[i].array() == s.policy.gains[i].array()).all());
    largest_past_gain = std::max(
        {largest_past_gain, std::abs(s.policy.gains[i](0, 1)), std::abs(s.policy.gains[i](0, 3))});
  }
  // The dead time matters to the feedback: the gains on q_{i-1}, q_{i-2} are not zero.
  INFO("largest gain on a past control " << largest_past_gain);
  CHECK(largest_past_gain > 1e-3);
  fs::remove_all(dir);
}

// First-order plus dead time as an ode: dy/dt = (2 v(t - 0.3) - y) / 1.5, dt = 0.1. The engine
// carries v_{i-1..i-3} (window k = 2).
Problem DeadTimeOde() {
  expr::ModelSpec spec;
  spec.kind = expr::ModelSpec::Kind::kOde;
  spec.dt = 0.1;
  spec.states = {"y"};
  spec.controls = {"v"};
  spec.equations = {{"y", "(2*delay(v, 0.3) - y)/1.5"}};
  Problem problem;
  problem.dynamics = expr::CompileModel(spec);
  const int n = problem.state_dim(), k = problem.num_delays();
  Matrix weight = Matrix::Zero(n, n);
  weight(0, 0) = 1.0;
  Vector target = Vector::Zero(n);
  target[0] = 1.0;
  problem.stage_cost = std::make_shared<QuadraticWindowCost>(weight, Matrix::Constant(1, 1, 0.01),
                                                             target, CostWindow::kCurrent, k);
  problem.terminal_cost = std::make_shared<QuadraticWindowCost>(10 * weight, Matrix(0, 0), target,
                                                                CostWindow::kCurrent, k);
  problem.horizon = 30;
  problem.time_step = 0.1;
  problem.initial_history = Matrix::Zero(n, k + 1);
  problem.initial_history.row(1).setConstant(0.25);  // v_{-1} = v_{-2} = v_{-3} = 0.25
  problem.state_names = spec.states;
  problem.control_names = spec.controls;
  return problem;
}

TEST_CASE("an ode with delay(v, 0.3): the policy read back drives the plant as the solver's",
          "[output][policy]") {
  // The same model as a config (what result.json records of it: k, the fingerprint).
  const ProblemConfig config = ParseProblemConfig(
      "model:\n  type: ode\n  dt: 0.1\n  states: [y]\n  controls: [v]\n"
      "  equations:\n    y: \"(2*delay(v, 0.3) - y)/1.5\"\n"
      "horizon: 30\ninitial_state: [0]\n"
      "cost: {state_weight: 1, control_weight: 0.01, terminal_weight: 10}\n",
      "fopdt.yaml");
  const Problem problem = DeadTimeOde();
  const ControlHistory* carried = problem.dynamics->control_history();
  REQUIRE(carried);
  REQUIRE(problem.dynamics->model_state_dim() == 1);
  REQUIRE(problem.state_dim() == 2);
  REQUIRE(problem.num_delays() == 2);
  Solver solver(problem, config.solver);
  const SolveSummary summary = solver.Solve(Matrix::Zero(1, 30));
  REQUIRE(summary.status == SolverStatus::kConverged);
  const fs::path dir =
      fs::temp_directory_path() / ("ddpd_policy_ode_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  WriteSolveOutput({config, problem, summary, solver.trajectory(), solver.policy(), true, "test"},
                   dir.string(), "both");
  CHECK(Lines(Read(dir / "trajectory.csv")).front() == "i,t,y,v");
  const auto past = Lines(Read(dir / "past_gains.csv"));
  REQUIRE(past.size() == 1 + 30 * 3);  // lags 1..k+1 = 3 of the one carried control
  CHECK(past[3].substr(0, 8) == "0,3,1,1,");
  CHECK(past[3].substr(past[3].size() - 8) == ",v,v[-3]");

  const PolicyFile file = LoadPolicyFile((dir / "result.json").string());
  fs::remove_all(dir);
  ClosedLoopPolicy solved;  // the solver's own policy over (y, p)
  solved.nominal_states = solver.trajectory().states.rightCols(31);
  solved.nominal_controls = solver.trajectory().controls;
  solved.gains = solver.policy().gains;
  CHECK((file.policy.nominal_states.array() == solved.nominal_states.array()).all());
  for (int i = 0; i < 30; ++i)
    CHECK((file.policy.gains[i].array() == solved.gains[i].array()).all());

  // Noisy closed loops: the same controls, bit for bit, from the file as from the solver; and
  // the past-control gains act (without them the applied controls differ).
  SimulationOptions options;
  options.samples = 3;
  options.noise_sigma = 0.2;
  options.seed = 7;
  options.threads = 1;
  const auto from_solver = SimulatePolicy(problem, solved, options);
  const auto from_file = SimulatePolicy(problem, file.policy, options);
  ClosedLoopPolicy without_past = file.policy;
  for (Matrix& K : without_past.gains)
    for (int j = 0; j <= 2; ++j) K.col(j * 2 + 1).setZero();
  const auto no_past = SimulatePolicy(problem, without_past, options);
  double change = 0;
  for (int s = 0; s < 3; ++s) {
    CHECK((from_file[s].controls.array() == from_solver[s].controls.array()).all());
    CHECK((from_file[s].states.array() == from_solver[s].states.array()).all());
    change = std::max(change, (no_past[s].controls - from_file[s].controls).cwiseAbs().maxCoeff());
  }
  INFO("largest change of an applied control without the past-control gains: " << change);
  CHECK(change > 1e-3);
  // samples.csv shows the model's state y and the control v, not the carried past controls.
  const auto rows =
      Lines(SamplesCsv(problem, 3, [&](size_t s) -> const SampleOutcome& { return from_file[s]; }));
  CHECK(rows.front() == "sample,i,t,y,v");
  REQUIRE(rows.size() == 1 + 3 * 31);
  for (const std::string& row : rows) CHECK(std::count(row.begin(), row.end(), ',') == 4);
}

TEST_CASE("a policy file of version 1 (written before past controls) still loads", "[policy]") {
  // Written by ddpd 0.1.0 (a policy without a version): tiny discrete model h, q, k = 1, N = 3.
  const std::string path =
      std::string(DDPD_SOURCE_DIR) + "/tests/unit/config/data/policy_version1_result.json";
  const PolicyFile file = LoadPolicyFile(path);
  CHECK(file.version == 1);
  CHECK(file.past_controls.empty());
  CHECK(file.delay_steps == 1);
  REQUIRE(file.policy.nominal_states.rows() == 1);
  REQUIRE(file.policy.nominal_states.cols() == 4);
  CHECK(file.policy.nominal_states(0, 1) == 0.6812731689432893);
  CHECK(file.policy.nominal_controls(0, 0) == -2.687268310567108);
  REQUIRE(file.policy.gains.size() == 3);
  REQUIRE(file.policy.gains[0].cols() == 2);
  // The numbers of its gains.csv.
  CHECK(file.policy.gains[0](0, 0) == -2.063313581909893);
  CHECK(file.policy.gains[0](0, 1) == -2.7706494325346784);
  CHECK(file.policy.gains[2](0, 1) == -0.9545454545454546);
}

TEST_CASE("a policy version this ddpd does not know is refused at its line", "[policy]") {
  const std::string path =
      std::string(DDPD_SOURCE_DIR) + "/tests/unit/config/data/policy_version1_result.json";
  nlohmann::json doc = nlohmann::json::parse(Read(path));
  doc["policy"]["version"] = 3;
  try {
    ParsePolicyText(doc.dump(2), "p.json");
    FAIL("accepted");
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    INFO(what);
    CHECK(what.find("policy.version") != std::string::npos);
    CHECK(what.find("expected 1 or 2") != std::string::npos);
  }
  doc["policy"]["version"] = 2;  // version 2 without its past controls
  CHECK_THROWS_AS(ParsePolicyText(doc.dump(2), "p.json"), ConfigError);
}

TEST_CASE("controls CSV: the model's control names, or u1..um", "[output]") {
  const std::vector<std::string> names = {"v", "w"};
  // A row without every control (a trajectory's last) is skipped, as for u1..um.
  std::istringstream named_two("i,t,Tm,v,w\n0,0,1,0.5,-1\n1,0.1,2,,\n2,0.2,3,1.5,2\n");
  const Matrix u = ReadControlsCsv(named_two, "a.csv", names, 2);
  CHECK(u(0, 0) == 0.5);
  CHECK(u(1, 0) == -1);
  CHECK(u(0, 1) == 1.5);
  std::istringstream numbered("u2,u1\n1,2\n");
  const Matrix from_numbered = ReadControlsCsv(numbered, "b.csv", names, 1);
  CHECK(from_numbered(0, 0) == 2);  // u1 is the first control, v
  CHECK(from_numbered(1, 0) == 1);
  std::istringstream missing("i,v\n0,1\n");
  try {
    ReadControlsCsv(missing, "c.csv", names, 1);
    FAIL("accepted");
  } catch (const ConfigError& e) {
    CHECK(std::string(e.what()).find(
              "c.csv:1: initial_controls.file: expected a header with columns v, w (m = 2), "
              "found no column 'w' in 'i,v'") != std::string::npos);
  }
  std::istringstream bad("v,w\n1,x\n");
  try {
    ReadControlsCsv(bad, "d.csv", names, 1);
    FAIL("accepted");
  } catch (const ConfigError& e) {
    CHECK(std::string(e.what()).find("d.csv:2:3: initial_controls.file: column w: expected a "
                                     "finite number, found 'x'") != std::string::npos);
  }
}

TEST_CASE("column names: the model's own, else x1..xn and u1..um", "[output]") {
  Solved s;
  ColumnNames names = NamesOf(s.problem);
  CHECK(names.own);
  CHECK(names.states == std::vector<std::string>{"h"});  // model_state_dim(): not p
  CHECK(PastControlName("q", 3) == "q[-3]");
  s.problem.state_names.clear();
  names = NamesOf(s.problem);
  CHECK(!names.own);
  CHECK(names.states == std::vector<std::string>{"x1"});
  CHECK(names.controls == std::vector<std::string>{"u1"});
}

}  // namespace
}  // namespace ddpd::io
