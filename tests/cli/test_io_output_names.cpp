// SPDX-License-Identifier: BSD-3-Clause
// The names in the outputs: an ode or discrete model's own names for its states and controls
// head every CSV column and fill result.json's problem.state_names / control_names; a built-in
// model keeps x1..xn, u1..um (and d1..dm for the feedforward). Checked on every shipped config
// through solve, simulate and mpc; a trajectory.csv with named controls warm-starts a solve, and
// a result.json written before the policy had a version still drives simulate.

#include <sys/wait.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli_runner.hpp"

namespace {

namespace fs = std::filesystem;
using cli::Read;
using cli::TempDir;
using cli::Write;
using nlohmann::json;

// `ddpd ARGS` run in the source directory (the network configs name data/*.json relative to
// it); its exit code.
int RunInSource(const std::string& args) {
  const std::string command =
      "cd '" + cli::kSource + "' && " + std::string(DDPD_BINARY) + " " + args + " >/dev/null 2>&1";
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string FirstLine(const fs::path& path) {
  const std::string text = Read(path);
  return text.substr(0, text.find('\n'));
}

std::string Join(const std::vector<std::string>& parts) {
  std::string out;
  for (const std::string& part : parts) out += (out.empty() ? "" : ",") + part;
  return out;
}

std::vector<std::string> Numbered(const std::string& prefix, int count) {
  std::vector<std::string> names;
  for (int r = 1; r <= count; ++r) names.push_back(prefix + std::to_string(r));
  return names;
}

bool Named(const json& model) {
  const std::string type = model.value("type", "");
  return type == "ode" || type == "discrete";
}

// The shipped configs that solve (the train_* configs are `ddpd train`'s).
std::vector<std::string> SolveConfigs() {
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(fs::path(cli::kSource) / "configs"))
    if (entry.path().extension() == ".yaml" &&
        entry.path().filename().string().rfind("train_", 0) != 0)
      names.push_back(entry.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

// The state columns of a samples.csv of a plant: its own names, or x1..xn (n from the header).
std::vector<std::string> PlantStates(const json& plant, const std::string& header, int m) {
  if (Named(plant)) return plant.at("states").get<std::vector<std::string>>();
  const int fields = static_cast<int>(std::count(header.begin(), header.end(), ',')) + 1;
  return Numbered("x", fields - 3 - m);
}

bool Finished(int code) { return code == 0 || code == 5; }  // 5: not converged in 1 iteration

}  // namespace

TEST_CASE("every shipped config's outputs carry its model's names", "[names]") {
  TempDir tmp;
  const std::vector<std::string> configs = SolveConfigs();
  REQUIRE(configs.size() >= 15);
  int named = 0;
  for (const std::string& name : configs) {
    INFO(name);
    const fs::path solve = tmp.path / "solve", sim = tmp.path / "sim", mpc = tmp.path / "mpc";
    const std::string fast = " -q --no-timings --set solver.max_iterations=1";
    REQUIRE(Finished(RunInSource("solve configs/" + name + fast + " -o " + solve.string())));
    const json result = json::parse(Read(solve / "result.json"));
    const json& model = result.at("config").at("model");
    const int m = result.at("problem").at("control_dim");
    std::vector<std::string> states, controls, feedforward;
    if (Named(model)) {
      ++named;
      states = model.at("states").get<std::vector<std::string>>();
      controls = model.at("controls").get<std::vector<std::string>>();
      feedforward = controls;
      CHECK(result.at("problem").at("state_names") == json(states));
      CHECK(result.at("problem").at("control_names") == json(controls));
    } else {
      states = Numbered("x", result.at("problem").at("state_dim"));
      controls = Numbered("u", m);
      feedforward = Numbered("d", m);
      CHECK_FALSE(result.at("problem").contains("state_names"));
    }
    CHECK(FirstLine(solve / "trajectory.csv") == "i,t," + Join(states) + "," + Join(controls));
    CHECK(FirstLine(solve / "feedforward.csv") == "i," + Join(feedforward));
    CHECK(FirstLine(solve / "gains.csv") ==
          (Named(model) ? "i,j,row,col,value,control,state" : "i,j,row,col,value"));
    if (Named(model)) {  // the first gain entry: K_0(0)[1, 1], of the first control and state
      const std::string gains = Read(solve / "gains.csv");
      const std::string rows = gains.substr(gains.find('\n') + 1);
      const std::string line = rows.substr(0, rows.find('\n'));
      CHECK(line.substr(line.size() - controls[0].size() - states[0].size() - 2) ==
            "," + controls[0] + "," + states[0]);
    }

    REQUIRE(Finished(RunInSource("simulate configs/" + name + fast + " --policy " +
                                 (solve / "result.json").string() +
                                 " --set simulation.samples=2 -o " + sim.string())));
    const json sim_config = json::parse(Read(sim / "summary.json")).at("config");
    const json sim_plant =
        sim_config.contains("simulation") && sim_config.at("simulation").contains("plant")
            ? sim_config.at("simulation").at("plant").at("model")
            : model;
    // A constrained problem's closed loop has one more column, its violation (docs/outputs.md).
    const std::string violation =
        result.at("summary").contains("constraint_violation") ? ",violation" : "";
    const auto without_violation = [&violation](std::string header) {
      CHECK(header.size() >= violation.size());
      CHECK(header.compare(header.size() - violation.size(), violation.size(), violation) == 0);
      return header.substr(0, header.size() - violation.size());
    };
    const std::string samples = without_violation(FirstLine(sim / "samples.csv"));
    const std::vector<std::string> sim_states = PlantStates(sim_plant, samples, m);
    const std::vector<std::string> sim_controls = Named(sim_plant) ? controls : Numbered("u", m);
    CHECK(samples == "sample,i,t," + Join(sim_states) + "," + Join(sim_controls));
    CHECK(FirstLine(sim / "stats.csv").rfind("i,t,count,nominal_" + sim_states[0], 0) == 0);

    REQUIRE(Finished(RunInSource("mpc configs/" + name + fast +
                                 " --set mpc.samples=1 --set mpc.steps=2 --set "
                                 "mpc.max_iterations=1 -o " +
                                 mpc.string())));
    const json mpc_config = json::parse(Read(mpc / "summary.json")).at("config");
    const json mpc_plant = mpc_config.contains("mpc") && mpc_config.at("mpc").contains("plant")
                               ? mpc_config.at("mpc").at("plant").at("model")
                               : model;
    const std::string mpc_samples = without_violation(FirstLine(mpc / "samples.csv"));
    CHECK(mpc_samples == "sample,i,t," + Join(PlantStates(mpc_plant, mpc_samples, m)) + "," +
                             Join(Named(mpc_plant) ? controls : Numbered("u", m)));
  }
  CHECK(named >= 4);  // the expression-model configs
}

TEST_CASE("a trajectory.csv with the model's control names warm-starts a solve", "[names]") {
  TempDir tmp;
  const std::string config = cli::Config("heated_tanks_transport.yaml");
  const fs::path first = tmp.path / "first", again = tmp.path / "again", old = tmp.path / "old";
  REQUIRE(cli::Run("solve " + config + " -q --no-timings -o " + first.string()) == 0);
  const std::string warm = " --set initial_controls.file=" + (first / "trajectory.csv").string();
  REQUIRE(cli::Run("solve " + config + " -q --no-timings -o " + again.string() + warm) == 0);
  const double j_first = json::parse(Read(first / "result.json"))["summary"]["final_cost"];
  const json again_result = json::parse(Read(again / "result.json"));
  // From the solution itself the solve starts at its cost.
  CHECK(again_result["summary"]["initial_cost"].get<double>() == Approx(j_first).epsilon(1e-12));
  // A file that names the controls u1..um (an earlier ddpd's) still reads.
  const std::string header = FirstLine(first / "trajectory.csv");
  const json model = again_result["config"]["model"];
  const auto controls = model["controls"].get<std::vector<std::string>>();
  std::string text = Read(first / "trajectory.csv");
  std::string renamed = "i,t";
  for (const auto& s : model["states"]) renamed += "," + s.get<std::string>();
  for (size_t c = 1; c <= controls.size(); ++c) renamed += ",u" + std::to_string(c);
  REQUIRE(header != renamed);
  Write(tmp.path / "u.csv", renamed + text.substr(text.find('\n')));
  REQUIRE(cli::Run("solve " + config + " -q --no-timings -o " + old.string() +
                   " --set initial_controls.file=" + (tmp.path / "u.csv").string()) == 0);
  CHECK(json::parse(Read(old / "result.json"))["summary"]["initial_cost"] ==
        again_result["summary"]["initial_cost"]);
}

TEST_CASE("a result.json written before the policy had a version drives simulate", "[names]") {
  TempDir tmp;
  // The file's own model (tests/unit/config/data/policy_version1_result.json), as a config.
  const std::string policy = cli::kSource + "/tests/unit/config/data/policy_version1_result.json";
  Write(tmp.path / "tiny.yaml",
        "model:\n  type: discrete\n  dt: 0.1\n  states: [h]\n  controls: [q]\n"
        "  equations:\n    h: \"0.9*h + 0.05*lag(h, 1) + 0.1*q\"\n"
        "horizon: 3\ninitial_state: [1]\n"
        "cost: {state_weight: 1, control_weight: 0.1, terminal_weight: 1}\n");
  const fs::path out = tmp.path / "sim";
  REQUIRE(cli::Run("simulate " + (tmp.path / "tiny.yaml").string() + " -q --no-timings --policy " +
                   policy + " --set simulation.samples=1 --set simulation.noise=0 -o " +
                   out.string()) == 0);
  const std::string samples = Read(out / "samples.csv");
  CHECK(samples.substr(0, samples.find('\n')) == "sample,i,t,h,q");
  // Without noise the policy reproduces its nominal trajectory: the controls of the old file.
  CHECK(samples.find("0,0,0,1,-2.687268310567108\n") != std::string::npos);
}
