// SPDX-License-Identifier: BSD-3-Clause
// End-to-end runs of the ddpd executable: exit codes, files written (or not), the paper's
// CSTR result, warm start from a previous trajectory.csv, exact number round trip.

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli_runner.hpp"

namespace fs = std::filesystem;

namespace {

using cli::Config;
using cli::Read;
using cli::Run;
using cli::TempDir;

nlohmann::json ReadJson(const fs::path& path) { return nlohmann::json::parse(Read(path)); }

}  // namespace

TEST_CASE("cstr_paper.yaml converges and drives all four states to 0") {
  TempDir tmp;
  const fs::path out = tmp.path / "paper";
  REQUIRE(Run("solve " + Config("cstr_paper.yaml") + " -q -o " + out.string()) == 0);
  for (const char* file :
       {"result.json", "trajectory.csv", "iterations.csv", "feedforward.csv", "gains.csv"})
    CHECK(fs::exists(out / file));
  const auto result = ReadJson(out / "result.json");
  CHECK(result["summary"]["status"] == "converged");
  CHECK(result["summary"]["policy_at_final_trajectory"] == true);
  const auto& x = result["trajectory"]["x"];
  REQUIRE(x.size() == 101);
  // From |x_0| ~ 0.18 the terminal state is measured at ~3e-6; 1e-4 leaves margin for
  // rounding on other machines while still failing if any state is not driven to 0.
  for (double xi : x.back()) CHECK(std::abs(xi) < 1e-4);
  // Every state stays small over the last second too (not only at the final step).
  for (size_t i = 80; i < x.size(); ++i)
    for (double xi : x[i]) CHECK(std::abs(xi) < 1e-2);
  // J is a sum of nonnegative terms that grows with |x|: the converged cost is far below the
  // uncontrolled one (measured 2.443 vs 119.5).
  CHECK(result["summary"]["final_cost"].get<double>() <
        0.05 * result["summary"]["initial_cost"].get<double>());
  CHECK(result["problem"]["delay_steps"] == 10);  // derived: in problem, not in the config
  CHECK(result["policy"]["gains"].size() == 100);
  CHECK(result["policy"]["gains"][0].size() == 11);  // K_0..K_10
}

TEST_CASE("CSV numbers round-trip exactly to the JSON ones") {
  TempDir tmp;
  REQUIRE(Run("solve " + Config("cstr_nodelay.yaml") + " -q -o " + tmp.path.string() + "/o") == 0);
  const auto result = ReadJson(tmp.path / "o/result.json");
  std::ifstream csv(tmp.path / "o/trajectory.csv");
  std::string line;
  std::getline(csv, line);
  CHECK(line == "i,t,x1,x2,x3,x4,u1,u2");
  for (int i = 0; std::getline(csv, line); ++i) {
    std::stringstream fields(line);
    std::string field;
    std::vector<std::string> cols;
    while (std::getline(fields, field, ',')) cols.push_back(field);
    for (int r = 0; r < 4; ++r)
      CHECK(std::stod(cols[2 + r]) == result["trajectory"]["x"][i][r].get<double>());
    if (i < 100) CHECK(std::stod(cols[6]) == result["trajectory"]["u"][i][0].get<double>());
  }
}

TEST_CASE("a previous trajectory.csv warm-starts a new solve at the same cost") {
  TempDir tmp;
  const std::string first = (tmp.path / "first").string();
  REQUIRE(Run("solve " + Config("cstr_paper.yaml") + " -q -o " + first) == 0);
  const auto a = ReadJson(fs::path(first) / "result.json");
  REQUIRE(Run("solve " + Config("cstr_paper.yaml") + " -q -o " + (tmp.path / "second").string() +
              " --set initial_controls.file=" + first + "/trajectory.csv") == 0);
  const auto b = ReadJson(tmp.path / "second/result.json");
  // Controls round-trip exactly and the rollout is deterministic: the same J to the last bit.
  CHECK(b["summary"]["initial_cost"].get<double>() == a["summary"]["final_cost"].get<double>());
  CHECK(b["summary"]["iterations"].get<int>() <= 2);
  CHECK(b["summary"]["status"] == "converged");
}

TEST_CASE("the same config gives byte-identical trajectories and gains") {
  TempDir tmp;
  REQUIRE(Run("solve " + Config("cstr_paper.yaml") + " -q -o " + (tmp.path / "a").string()) == 0);
  REQUIRE(Run("solve " + Config("cstr_paper.yaml") + " -q -o " + (tmp.path / "b").string()) == 0);
  for (const char* file : {"trajectory.csv", "gains.csv", "feedforward.csv"})
    CHECK(Read(tmp.path / "a" / file) == Read(tmp.path / "b" / file));
}

TEST_CASE("invalid input exits 2 and writes nothing") {
  TempDir tmp;
  const fs::path out = tmp.path / "never";
  const fs::path bad = tmp.path / "bad.yaml";
  std::ofstream(bad)
      << "model: {type: cstr, dt: 0.05, delay: 0.5}\nhorizon: 10\n";  // no cost, no state
  CHECK(Run("solve " + bad.string() + " -o " + out.string()) == 2);
  CHECK(Run("solve " + (tmp.path / "missing.yaml").string() + " -o " + out.string()) == 2);
  CHECK(Run("solve " + Config("cstr_paper.yaml") + " --set model.delay=-0.33 -o " + out.string()) ==
        2);
  CHECK(Run("solve " + Config("cstr_paper.yaml") +
            " --set initial_controls.file=/nonexistent.csv -o " + out.string()) == 2);
  CHECK(Run("solve " + Config("cstr_paper.yaml") + " --bogus-flag") == 2);
  CHECK(Run("") == 2);  // no subcommand
  CHECK(!fs::exists(out));
  // Nothing staged next to it either.
  CHECK(std::distance(fs::directory_iterator(tmp.path), fs::directory_iterator()) == 1);
}

TEST_CASE("an output directory is replaced as a whole, and never if it holds foreign files") {
  TempDir tmp;
  const fs::path out = tmp.path / "o";
  REQUIRE(Run("solve " + Config("linear_delayed.yaml") + " -q --format json -o " + out.string()) ==
          0);
  CHECK(fs::exists(out / "result.json"));
  CHECK(!fs::exists(out / "trajectory.csv"));
  REQUIRE(Run("solve " + Config("linear_delayed.yaml") + " -q --format csv -o " + out.string()) ==
          0);
  CHECK(!fs::exists(out / "result.json"));  // not mixed with the earlier run's files
  CHECK(fs::exists(out / "trajectory.csv"));
  std::ofstream(out / "notes.txt") << "mine";
  CHECK(Run("solve " + Config("linear_delayed.yaml") + " -q -o " + out.string()) == 2);
  CHECK(Read(out / "notes.txt") == "mine");
}

TEST_CASE("an interrupted solve leaves neither the output directory nor a staging directory") {
  TempDir tmp;
  const fs::path out = tmp.path / "fine";
  const pid_t child = ::fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    // The default action for SIGINT, whatever the test runner set (an ignored signal would be
    // inherited through exec), and nothing blocked.
    ::signal(SIGINT, SIG_DFL);
    sigset_t none;
    sigemptyset(&none);
    ::sigprocmask(SIG_SETMASK, &none, nullptr);
    const std::string config = Config("cstr_luus_fine.yaml"), dir = out.string();
    ::execl(DDPD_BINARY, DDPD_BINARY, "solve", config.c_str(), "-q", "-o", dir.c_str(), nullptr);
    ::_exit(127);
  }
  // The solve takes ~2 s; 0.3 s lands the interrupt inside it on this machine. The outcome is
  // checked either way, so a faster or slower machine changes which branch runs, not the result.
  ::usleep(300 * 1000);
  ::kill(child, SIGINT);
  int status = 0;
  REQUIRE(::waitpid(child, &status, 0) == child);
  if (WIFSIGNALED(status)) {
    CHECK(WTERMSIG(status) == SIGINT);
    CHECK(!fs::exists(out));
  } else {
    // Finished before the signal arrived (or it was held back during the rename and the
    // process ended first): then the result is complete.
    REQUIRE(WIFEXITED(status));
    CHECK(WEXITSTATUS(status) == 0);
    for (const char* file :
         {"result.json", "trajectory.csv", "iterations.csv", "feedforward.csv", "gains.csv"})
      CHECK(fs::exists(out / file));
  }
  for (const auto& entry : fs::directory_iterator(tmp.path)) {
    const std::string name = entry.path().filename().string();
    INFO(name);
    CHECK(name.rfind(".fine.", 0) != 0);  // no .fine.partial-PID or .fine.old-PID left
  }
}

// solver.time_limit: the result is written (status time_limit) and the exit code is 5, as for
// every solve that did not converge; the resolved config records the limit.
TEST_CASE("a solve that reaches solver.time_limit is written and exits 5") {
  TempDir tmp;
  const fs::path out = tmp.path / "limited";
  CHECK(Run("solve " + Config("cstr_paper.yaml") + " -q --set solver.time_limit=1e-9 -o " +
            out.string()) == 5);
  const nlohmann::json result = ReadJson(out / "result.json");
  CHECK(result["summary"]["status"] == "time_limit");
  CHECK(result["summary"]["termination_reason"] == "time_limit");
  CHECK(result["summary"]["iterations"] == 1);
  CHECK(result["config"]["solver"]["time_limit"] == 1e-9);
  CHECK(fs::exists(out / "trajectory.csv"));
}
