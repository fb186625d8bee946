// SPDX-License-Identifier: BSD-3-Clause
// ddpd mpc end to end: the files and their columns, byte-identical output across thread counts
// with --no-timings, the network observer on the pendulum (replacing and Kalman), and
// simulation.observer: network / kalman.

#include <catch2/catch.hpp>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli_runner.hpp"
#include "test_helpers.hpp"

namespace fs = std::filesystem;

namespace {

const std::string kCstr = R"(model: {type: cstr, dt: 0.05, delay: 0.1}
initial_state: [0.15, -0.03, 0.1, 0.0]
horizon: 20
cost: {state_weight: 1, control_weight: 0.1, terminal_weight: 1}
mpc:
  steps: 30
  horizon: 10
  max_iterations: 2
  samples: 5
  seed: 3
  noise: 0.05
)";

std::string FirstLine(const std::string& text) { return text.substr(0, text.find('\n')); }

// The network config with its weights file by absolute path (ctest runs in the build folder).
std::string NetworkConfig(const cli::TempDir& tmp) {
  std::string text = cli::Read(cli::Config("pendulum_rnn_swingup.yaml"));
  const std::string from = "weights: data/pendulum_rnn.json";
  const auto at = text.find(from);
  REQUIRE(at != std::string::npos);
  text.replace(at, from.size(), "weights: " + cli::kSource + "/data/pendulum_rnn.json");
  const fs::path path = tmp.path / "network.yaml";
  cli::Write(path, text);
  return path.string();
}

size_t Lines(const std::string& text) {
  return static_cast<size_t>(std::count(text.begin(), text.end(), '\n'));
}

TEST_CASE("mpc: files, columns and summary fields", "[mpc]") {
  cli::TempDir tmp;
  cli::Write(tmp.path / "c.yaml", kCstr);
  const fs::path out = tmp.path / "out";
  REQUIRE(cli::Run("mpc " + (tmp.path / "c.yaml").string() + " -q -o " + out.string()) == 0);
  const std::string samples = cli::Read(out / "samples.csv"), steps = cli::Read(out / "steps.csv");
  CHECK(FirstLine(samples) == "sample,i,t,x1,x2,x3,x4,u1,u2");
  CHECK(FirstLine(steps) ==
        "sample,i,horizon,solve_time_s,solve_cpu_s,iterations,status,predicted_cost");
  CHECK(Lines(samples) == 1 + 5 * 31);  // steps + 1 states per sample (none diverges here)
  CHECK(Lines(steps) == 1 + 5 * 30);    // a re-solve every step
  const auto s = nlohmann::json::parse(cli::Read(out / "summary.json"));
  CHECK(s["samples"] == 5);
  CHECK(s["diverged"] == 0);
  for (const char* key : {"mean", "std", "median", "p05", "p95"}) CHECK(s["cost"][key].is_number());
  // The first plan (10 steps) does not reach step 30: no reference for the final-state error.
  CHECK(s["final_state_error"]["mean"].is_null());
  CHECK_FALSE(s.contains("final_angle_error_deg"));  // not a pendulum-like plant
  for (const char* key : {"median", "p95", "max"})
    CHECK(s["resolve_time_s"][key].get<double>() > 0);
  CHECK(
      s["real_time_factor"].get<double>() ==
      Approx(0.05 / s["resolve_time_s"]["p95"].get<double>()).epsilon(1e-12));  // the same division
  CHECK(s["config"]["mpc"]["steps"] == 30);
  CHECK(s["observer"] == "none");
}

TEST_CASE("mpc: the same files on 1 and 2 threads with --no-timings", "[mpc]") {
  cli::TempDir tmp;
  cli::Write(tmp.path / "c.yaml", kCstr);
  std::vector<fs::path> outs;
  for (int threads : {1, 2}) {
    outs.push_back(tmp.path / ("t" + std::to_string(threads)));
    REQUIRE(cli::Run("mpc " + (tmp.path / "c.yaml").string() +
                     " -q --no-timings --set mpc.threads=" + std::to_string(threads) + " -o " +
                     outs.back().string()) == 0);
  }
  for (const char* file : {"samples.csv", "steps.csv"})
    CHECK(cli::Read(outs[0] / file) == cli::Read(outs[1] / file));
  auto a = nlohmann::json::parse(cli::Read(outs[0] / "summary.json"));
  auto b = nlohmann::json::parse(cli::Read(outs[1] / "summary.json"));
  CHECK(a["resolve_time_s"]["p95"].is_null());
  CHECK(cli::Read(outs[0] / "steps.csv").find(",,") != std::string::npos);  // empty time cells
  for (auto* j : {&a, &b}) {
    (*j)["config"]["mpc"].erase("threads");
    (*j)["output"].erase("directory");
    (*j)["config"]["output"].erase("directory");
  }
  CHECK(a == b);
}

TEST_CASE("mpc: the kalman observer gives the same files on 1 and 2 threads", "[mpc]") {
  // Each worker keeps its own filter, reset per sample: the thread count must not show.
  cli::TempDir tmp;
  const std::string cfg = NetworkConfig(tmp);
  std::vector<std::string> samples;
  for (int threads : {1, 2}) {
    const fs::path out = tmp.path / ("t" + std::to_string(threads));
    REQUIRE(cli::Run("mpc " + cfg + " -q --no-timings -o " + out.string() +
                     " --set solver.max_iterations=2 --set 'mpc={steps: 5, horizon: 5, "
                     "max_iterations: 1, samples: 2, noise: 0.2, observer: kalman, threads: " +
                     std::to_string(threads) +
                     ", plant: {model: {type: pendulum, dt: 0.02, length: 1.1}, "
                     "initial_state: [0, 0]}}'") == 0);
    samples.push_back(cli::Read(out / "samples.csv") + cli::Read(out / "steps.csv"));
  }
  CHECK(samples[0] == samples[1]);
}

TEST_CASE("mpc: a network on the pendulum through the observer", "[mpc]") {
  cli::TempDir tmp;
  const fs::path out = tmp.path / "out";
  // A short run (10 steps of the swing-up) keeps the test fast; the full one is
  // scripts/mpc_pendulum.sh.
  REQUIRE(cli::Run("mpc " + NetworkConfig(tmp) + " -q --no-timings -o " + out.string() +
                   " --set solver.max_iterations=5 --set 'mpc={steps: 10, horizon: 10, "
                   "max_iterations: 1, samples: 2,"
                   " noise: 0.2, plant: {model: {type: pendulum, dt: 0.02, damping: 0.05}, "
                   "initial_state: [0, 0]}}'") == 0);
  const auto s = nlohmann::json::parse(cli::Read(out / "summary.json"));
  CHECK(s["observer"] == "network");  // the default for a network on an observed plant
  CHECK(FirstLine(cli::Read(out / "samples.csv")) == "sample,i,t,x1,x2,u1");  // the plant's states
  REQUIRE(s["final_angle_error_deg"]["max"].is_number());
  // From the last samples.csv row: |theta - pi| in degrees.
  std::istringstream rows(cli::Read(out / "samples.csv"));
  std::string line, last;
  while (std::getline(rows, line)) last = line;
  const double theta =
      std::stod(last.substr(last.find(',', last.find(',', last.find(',') + 1) + 1) + 1));
  const double expected = std::abs(std::remainder(theta - M_PI, 2 * M_PI)) * 180 / M_PI;
  const double max = s["final_angle_error_deg"]["max"].get<double>();
  CHECK(max >= expected - 1e-12);  // sample 1 is the last row; max covers it
}

TEST_CASE(
    "mpc: with the kalman observer the network swing-up ends upright on a more damped pendulum",
    "[mpc]") {
  // The pendulum MPC target on one of its mismatched plants (damping 0.05 instead of 0.01),
  // noiseless: the whole 50-step shrinking-horizon swing-up, 3 iterations per re-solve. Measured:
  // 0.80 degrees from upright with the Kalman filter, 27.7 with the visible states replaced (the
  // hidden velocity then follows the network's lightly damped dynamics). 5 degrees is the
  // issue's bound; the replacing observer's run shows that the bound can fail.
  if (ddpd::test::kUnderSanitizers) return;  // a full swing-up: minutes there; Release runs it
  cli::TempDir tmp;
  std::vector<double> errors;
  for (const std::string observer : {"kalman", "network"}) {
    const fs::path out = tmp.path / observer;
    REQUIRE(cli::Run("mpc " + NetworkConfig(tmp) + " -q --no-timings -o " + out.string() +
                     " --set 'mpc={shrinking: true, max_iterations: 3, samples: 1, observer: " +
                     observer + ", plant: {model: {type: pendulum, dt: 0.02, damping: 0.05}, " +
                     "initial_state: [0, 0]}}'") == 0);
    const auto s = nlohmann::json::parse(cli::Read(out / "summary.json"));
    errors.push_back(s["final_angle_error_deg"]["max"].get<double>());
  }
  INFO("final angle from upright: kalman " << errors[0] << " deg, network " << errors[1] << " deg");
  CHECK(errors[0] < 5.0);
  CHECK(errors[1] > 5.0);
}

TEST_CASE("mpc: control limits hold in every re-solve and in the applied control", "[mpc]") {
  cli::TempDir tmp;
  const fs::path out = tmp.path / "out";
  // |u| <= 5 on the pendulum; noise pushes the gains' corrections against the limit.
  REQUIRE(cli::Run("mpc " + cli::Config("pendulum_swingup_limited.yaml") + " -q --no-timings -o " +
                   out.string() +
                   " --set 'mpc={steps: 40, horizon: 40, shrinking: true, max_iterations: 2, "
                   "samples: 3, noise: 1.0}'") == 0);
  std::istringstream rows(cli::Read(out / "samples.csv"));
  std::string line;
  std::getline(rows, line);
  REQUIRE(line == "sample,i,t,x1,x2,u1");
  int at_limit = 0, controls = 0;
  while (std::getline(rows, line)) {
    const std::string u = line.substr(line.rfind(',') + 1);
    if (u.empty()) continue;  // the last state has no control
    ++controls;
    const double value = std::stod(u);
    CHECK(std::abs(value) <= 5.0);  // exactly: the clamp returns the bound itself
    if (std::abs(value) == 5.0) ++at_limit;
  }
  CHECK(controls == 3 * 40);
  CHECK(at_limit > 0);  // the limit is active: the check above could fail
}

TEST_CASE("simulate: observer network acts with every gain and changes the outcome", "[mpc]") {
  cli::TempDir tmp;
  const std::string cfg = NetworkConfig(tmp);
  const fs::path policy = tmp.path / "solve";
  REQUIRE(cli::Run("solve " + cfg + " -q --no-timings -o " + policy.string()) == 0);
  const std::string plant =
      " --set 'simulation.plant.model={type: pendulum, dt: 0.02, damping: 0.05}'";
  std::vector<std::string> finals;
  for (const std::string mode :
       {"--set simulation.feedback=all",
        "--set simulation.feedback=all --set simulation.observer=network",
        "--set simulation.feedback=all --set simulation.observer=kalman"}) {
    const fs::path out = tmp.path / ("sim" + std::to_string(finals.size()));
    REQUIRE(cli::Run("simulate " + cfg + " -q --policy " + (policy / "result.json").string() +
                     " -o " + out.string() + plant + " " + mode) == 0);
    const std::string samples = cli::Read(out / "samples.csv");
    finals.push_back(samples.substr(samples.rfind('\n', samples.size() - 2)));
    const auto s = nlohmann::json::parse(cli::Read(out / "summary.json"));
    const nlohmann::json observer =
        s["config"]["simulation"].value("observer", nlohmann::json("none"));
    if (finals.size() == 3)
      CHECK(observer["type"] == "kalman");
    else
      CHECK(observer == (finals.size() == 2 ? "network" : "none"));
  }
  // Without the observer the hidden-state gains are dropped; with it they act: another path;
  // and the Kalman filter's estimate is another again.
  CHECK(finals[0] != finals[1]);
  CHECK(finals[1] != finals[2]);
}

}  // namespace
