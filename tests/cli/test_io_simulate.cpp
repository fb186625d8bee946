// SPDX-License-Identifier: BSD-3-Clause
// ddpd simulate end to end: reproducibility of the written files, the keys of summary.json,
// and bad policies or plants rejected with exit code 2 and nothing written.

#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "ddpd/config/config_error.hpp"
#include "ddpd/formats/policy_file.hpp"

namespace fs = std::filesystem;

namespace {

const std::string kConfigs = std::string(DDPD_SOURCE_DIR) + "/configs/";

int Run(const std::string& args) {
  const int status =
      std::system((std::string(DDPD_BINARY) + " " + args + " >/dev/null 2>&1").c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string Read(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// One solved paper policy shared by the cases (solving takes ~20 ms).
struct Fixture {
  fs::path dir = fs::temp_directory_path() / ("ddpd_sim_test_" + std::to_string(::getpid()));
  std::string policy = (dir / "paper/result.json").string();
  Fixture() {
    fs::remove_all(dir);
    fs::create_directories(dir);
    REQUIRE(Run("solve " + kConfigs + "cstr_paper.yaml -q -o " + (dir / "paper").string()) == 0);
  }
  ~Fixture() { fs::remove_all(dir); }
  std::string Out(const std::string& name) const { return (dir / name).string(); }
};

}  // namespace

TEST_CASE_METHOD(Fixture,
                 "simulate writes the same bytes for the same seed, whatever the threads") {
  const std::string base = "simulate " + kConfigs + "cstr_paper.yaml -q --policy " + policy +
                           " --set simulation.samples=20";
  REQUIRE(Run(base + " --set simulation.threads=1 -o " + Out("a")) == 0);
  REQUIRE(Run(base + " --set simulation.threads=2 -o " + Out("b")) == 0);
  for (const char* file : {"samples.csv", "stats.csv"})
    CHECK(Read(Out("a") + "/" + file) == Read(Out("b") + "/" + file));
  auto a = nlohmann::json::parse(Read(Out("a") + "/summary.json"));
  auto b = nlohmann::json::parse(Read(Out("b") + "/summary.json"));
  CHECK(a["cost"] == b["cost"]);
  for (const char* key : {"samples", "diverged", "cost", "final_state_error", "feedback", "noise"})
    CHECK(a.contains(key));
  for (const char* key : {"mean", "std", "median", "p05", "p95", "per_sample"})
    CHECK(a["cost"].contains(key));
  for (const char* key : {"mean", "std", "max"}) CHECK(a["final_state_error"].contains(key));
  CHECK(a["samples"] == 20);
  CHECK(a["cost"]["per_sample"].size() == 20);
  CHECK(a["noise"] == 0.01);
}

TEST_CASE_METHOD(Fixture, "feedback gains hold the noisy reactor that open loop loses") {
  const std::string base = "simulate " + kConfigs + "cstr_paper.yaml -q --policy " + policy;
  REQUIRE(Run(base + " --set simulation.feedback=all -o " + Out("fb")) == 0);
  REQUIRE(Run(base + " --set simulation.feedback=none -o " + Out("ol")) == 0);
  auto fb = nlohmann::json::parse(Read(Out("fb") + "/summary.json"));
  auto ol = nlohmann::json::parse(Read(Out("ol") + "/summary.json"));
  // Measured with seed 1: final-state error 0.023 (gains) vs 0.74 (open loop), mean cost
  // 2.58 vs 146. A factor 5 on each is far inside both spreads and fails if the gains do nothing.
  CHECK(fb["final_state_error"]["mean"].get<double>() * 5 <
        ol["final_state_error"]["mean"].get<double>());
  CHECK(fb["cost"]["mean"].get<double>() * 5 < ol["cost"]["mean"].get<double>());
}

TEST_CASE_METHOD(Fixture, "simulate rejects policies that do not fit the plant") {
  const std::string never = Out("never");
  // Horizon longer than the policy's.
  CHECK(Run("simulate " + kConfigs + "cstr_paper.yaml --policy " + policy +
            " --set horizon=200 -o " + never) == 2);
  // Wrong state dimension: a linear 2-state plant.
  CHECK(Run("simulate " + kConfigs + "linear_delayed.yaml --policy " + policy + " -o " + never) ==
        2);
  // Missing and malformed policy files.
  CHECK(Run("simulate " + kConfigs + "cstr_paper.yaml --policy " + Out("none.json") + " -o " +
            never) == 2);
  std::ofstream(Out("broken.json")) << "{\"problem\": {\"state_dim\": 4}}";
  CHECK(Run("simulate " + kConfigs + "cstr_paper.yaml --policy " + Out("broken.json") + " -o " +
            never) == 2);
  std::ofstream(Out("notjson.json")) << "not json";
  CHECK(Run("simulate " + kConfigs + "cstr_paper.yaml --policy " + Out("notjson.json") + " -o " +
            never) == 2);
  // A bad simulation section.
  CHECK(Run("simulate " + kConfigs + "cstr_paper.yaml --policy " + policy +
            " --set simulation.noise=-1 -o " + never) == 2);
  CHECK(Run("simulate " + kConfigs + "cstr_paper.yaml --policy " + policy +
            " --set simulation.feedback={states: [5]} -o " + never) == 2);
  CHECK(Run("simulate " + kConfigs + "cstr_paper.yaml -o " + never) == 2);  // no --policy
  // A plant whose sizes do not fit the quadratic cost (n = 2 under a 4-state cost).
  CHECK(Run("simulate " + kConfigs + "cstr_paper.yaml --policy " + policy +
            " --set \"simulation.plant={model: {type: pendulum}, initial_state: [0, 0]}\" -o " +
            never) == 2);
  CHECK(!fs::exists(never));
}

TEST_CASE_METHOD(Fixture, "a policy solved without delay runs on the delayed plant") {
  REQUIRE(Run("solve " + kConfigs + "cstr_nodelay.yaml -q -o " + Out("classic")) == 0);
  // The policy belongs to the config's own model (no delay); the delayed reactor is the plant.
  REQUIRE(Run("simulate " + kConfigs + "cstr_nodelay.yaml -q --policy " + Out("classic") +
              "/result.json --set simulation.samples=1 --set simulation.noise=0 --set "
              "simulation.feedback=none --set 'simulation.plant={model: {type: cstr, dt: 0.05, "
              "delay: 0.5}, initial_state: [0.15, -0.03, 0.1, 0.0]}' -o " +
              Out("classic_on_delayed")) == 0);
  // The delayed config's own problem model is another one: refused.
  CHECK(Run("simulate " + kConfigs + "cstr_paper.yaml -q --policy " + Out("classic") +
            "/result.json -o " + Out("refused")) == 2);
  CHECK(!fs::exists(Out("refused")));
  auto summary = nlohmann::json::parse(Read(Out("classic_on_delayed") + "/summary.json"));
  auto delayed = nlohmann::json::parse(Read(dir / "paper/result.json"));
  CHECK(summary["policy"]["delay_steps"] == 0);
  CHECK(summary["plant"]["delay_steps"] == 10);
  // The cost is the config's cost over the delayed plant's window: cstr_paper.yaml has the same
  // weights, so it compares directly with Delayed DDP's optimum, which it cannot beat (measured
  // 3.88 vs 2.443, as when this ran under cstr_paper.yaml).
  CHECK(summary["cost"]["mean"].get<double>() > delayed["summary"]["final_cost"].get<double>());
}

// Found by reading policy_file.cpp while writing tests/fuzz/fuzz_policy.cpp (confirmed with its
// harness): the declared sizes were trusted before the contents were read. delay_steps =
// INT_MAX made n (k + 1) overflow an int (undefined behaviour), and declared sizes alone sized
// allocations: a 200-byte file with k = 3e8 allocated 2.4 GB. The large cases below asked the
// old code for 1.6 TB and 32 GB, which fail (std::bad_alloc, not a ConfigError) wherever memory
// plus swap is smaller and overcommit is not unlimited (the CI machine has 23 GB).
TEST_CASE("a policy file's declared sizes are checked against its contents before allocating") {
  auto policy = [](int n, const std::string& k, const std::string& x, const std::string& gains,
                   int m = 1, const std::string& u = "[[0]]") {
    return "{\"problem\": {\"state_dim\": " + std::to_string(n) +
           ", \"control_dim\": " + std::to_string(m) + ", \"delay_steps\": " + k +
           ", \"horizon\": 1, \"dt\": 1}, \"summary\": {\"final_cost\": 0, \"status\": "
           "\"converged\"},"
           " \"trajectory\": {\"x\": " +
           x + ", \"u\": " + u + "}, \"policy\": {\"gains\": " + gains + "}}";
  };
  auto error_of = [](const std::string& text) -> std::string {
    try {
      ddpd::io::ParsePolicyText(text, "p.json");
    } catch (const ddpd::io::ConfigError& e) {
      REQUIRE(e.issues().size() == 1);
      return e.issues()[0].key + ": " + e.issues()[0].message;
    }
    return "no error";
  };
  CHECK(error_of(policy(1, "0", "[[0], [0]]", "[[[[0]]]]")) == "no error");  // the valid base case
  CHECK(error_of(policy(1, "2147483647", "[[0], [0]]", "[[[[0]]]]")) ==
        "problem.delay_steps: expected an integer in 0..100000000, found 2147483647");
  // n = 20000 and m = 100 with real states and controls, k = 99999 but one gain block: K(0)
  // would be 100 x (20000 * 100000) doubles.
  auto zeros = [](int count) {
    std::string row = "[0";
    for (int c = 1; c < count; ++c) row += ",0";
    return row + "]";
  };
  const std::string x = "[" + zeros(20000) + ", " + zeros(20000) + "]", u = "[" + zeros(100) + "]";
  CHECK(error_of(policy(20000, "99999", x, "[[[[0]]]]", 100, u)) ==
        "policy.gains[0]: expected k+1 = 100000 gain blocks (problem.delay_steps = 99999), found a "
        "list of 1 entry");
  // A declared state_dim beyond the bound is rejected before anything is sized by it (the old
  // reader allocated 2 x n, 32 GB) ...
  CHECK(error_of(policy(2000000000, "0", "[[0], [0]]", "[[[[0]]]]")) ==
        "problem.state_dim: expected an integer in 0..100000000, found 2000000000");
  // ... and within it a state row shorter than state_dim is reported before the matrix exists.
  CHECK(error_of(policy(100000000, "0", "[[0], [0]]", "[[[[0]]]]")) ==
        "trajectory.x[0]: expected a list of 100000000 numbers, found a list of 1 entry");
  const ddpd::io::PolicyFile file =
      ddpd::io::ParsePolicyText(policy(1, "0", "[[0.5], [0.25]]", "[[[[2]]]]"), "p.json");
  CHECK(file.policy.nominal_states(0, 1) == 0.25);
  REQUIRE(file.policy.gains.size() == 1);
  CHECK(file.policy.gains[0](0, 0) == 2);
}
