// SPDX-License-Identifier: BSD-3-Clause
// What a new user trips over: documented behaviour that must hold. The t column as the
// decimal a user expects, result.json indented, every command-line override recorded, -q with -v
// rejected, a line on an interrupt, tabs in YAML indentation named, simulation.plant without a
// model, and line_search.alpha's default for type fixed.

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "cli_runner.hpp"
#include "ddpd/config/problem_config.hpp"
#include "ddpd/formats/json_layout.hpp"
#include "ddpd/formats/number_format.hpp"
#include "ddpd/formats/time_grid.hpp"

namespace fs = std::filesystem;
using cli::Config;
using cli::Read;
using cli::Run;
using cli::TempDir;

namespace {

nlohmann::json ReadJson(const fs::path& path) { return nlohmann::json::parse(Read(path)); }

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::stringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::vector<std::string> Cells(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream in(line);
  for (std::string cell; std::getline(in, cell, ',');) cells.push_back(cell);
  return cells;
}

const char* kLinear = R"(model: {type: linear, dt: 0.1, A: [[[1.0]], [[0.5]]], B: [[1.0]]}
initial_state: [1.0]
horizon: 5
cost: {state_weight: 1, control_weight: 1, terminal_weight: 1}
)";

}  // namespace

TEST_CASE("t = i dt is the decimal i D 10^e of dt's shortest text D 10^e") {
  using ddpd::io::FormatNumber;
  using ddpd::io::TimeAt;
  CHECK(FormatNumber(TimeAt(3, 0.05)) == "0.15");  // 3 * 0.05 prints 0.15000000000000002
  CHECK(FormatNumber(TimeAt(3, 0.1)) == "0.3");
  CHECK(FormatNumber(TimeAt(-10, 0.05)) == "-0.5");  // history times are negative
  CHECK(FormatNumber(TimeAt(0, 0.05)) == "0");
  CHECK(FormatNumber(TimeAt(1999, 0.001)) == "1.999");
  CHECK(FormatNumber(TimeAt(7, 2.5)) == "17.5");
  CHECK(FormatNumber(TimeAt(7, 3e5)) == "2100000");
  // Every i up to 10^5 on the usual grids: the double nearest to the exact decimal (strtod of
  // "q e E" is correctly rounded), which prints as that decimal.
  const std::vector<std::pair<double, std::pair<long long, int>>> grids = {
      {0.05, {5, -2}}, {0.1, {1, -1}}, {0.02, {2, -2}},    {0.001, {1, -3}},
      {0.3, {3, -1}},  {1.0, {1, 0}},  {0.0125, {125, -4}}};
  int mismatches = 0;
  for (const auto& [dt, decimal] : grids)
    for (long long i = -200; i <= 100000; ++i) {
      const std::string exact =
          std::to_string(i * decimal.first) + "e" + std::to_string(decimal.second);
      if (TimeAt(i, dt) != std::strtod(exact.c_str(), nullptr)) ++mismatches;
    }
  CHECK(mismatches == 0);
  // Outside the exact range the plain product stands (never a wrong time).
  CHECK(TimeAt(1LL << 52, 0.05) == static_cast<double>(1LL << 52) * 0.05);
}

namespace {
// Leaves digits in the stack below the caller's frame: the bytes a callee's buffer starts with.
[[gnu::noinline]] void FillStackWithDigits() {
  volatile char junk[8192];
  for (auto& c : junk) c = '7';
}
}  // namespace

TEST_CASE("TimeAt reads dt's exponent from its own text only, whatever the stack holds") {
  // TimeAt once parsed the exponent of to_chars' text (no NUL after it) with atoi, which read on
  // into stale stack bytes: with digits there the exponent was misread and t was wrong (this
  // test then saw 15 for 3 x 0.05, 2.1 for 7 x 3e5; valgrind: an uninitialised read; in CI a
  // flaky byte comparison of two runs in the instrumented build). Each expected value also
  // differs from the plain product where that would be the fallback.
  for (int round = 0; round < 3; ++round) {
    FillStackWithDigits();
    CHECK(ddpd::io::TimeAt(3, 0.1) == 0.3);  // the plain product is 0.30000000000000004
    FillStackWithDigits();
    CHECK(ddpd::io::TimeAt(3, 0.05) == 0.15);  // plain 0.15000000000000002
    FillStackWithDigits();
    CHECK(ddpd::io::TimeAt(7, 3e5) == 2100000);  // "3e+05": the '+' of a positive exponent
  }
}

TEST_CASE("the t column and the JSON times print as the user expects") {
  TempDir tmp;
  const fs::path out = tmp.path / "paper";
  REQUIRE(Run("solve " + Config("cstr_paper.yaml") + " -q --no-timings -o " + out.string()) == 0);
  const auto rows = Lines(Read(out / "trajectory.csv"));
  REQUIRE(rows.size() == 102);
  CHECK(Cells(rows[4])[1] == "0.15");  // i = 3
  for (size_t r = 1; r < rows.size(); ++r) {
    INFO(rows[r]);
    CHECK(Cells(rows[r])[1].size() <= 4);  // 0, 0.05, ..., 4.95, 5: no float noise
  }
  const auto result = ReadJson(out / "result.json");
  CHECK(result["trajectory"]["t"][3].dump() == "0.15");
  CHECK(result["history"]["t"][0].dump() == "-0.5");
  CHECK(result["history"]["t"][7].dump() == "-0.15");

  const fs::path sim = tmp.path / "sim";
  REQUIRE(Run("simulate " + Config("cstr_paper.yaml") + " -q --set simulation.samples=2 --policy " +
              (out / "result.json").string() + " -o " + sim.string()) == 0);
  for (const char* file : {"samples.csv", "stats.csv"}) {
    const auto lines = Lines(Read(sim / file));
    const size_t t_column = std::string(file) == "samples.csv" ? 2 : 1;
    for (size_t r = 1; r < lines.size(); ++r) {
      INFO(file << ": " << lines[r]);
      CHECK(Cells(lines[r])[t_column].size() <= 4);
    }
  }
}

TEST_CASE("result.json is indented, one number row per line, and parses to the same content") {
  const nlohmann::json value = {{"a", {1.5, 0.1, nullptr}},
                                {"b", {{"c", {{1, 2}, {3, 4}}}, {"e", nlohmann::json::array()}}},
                                {"s", "text"},
                                {"o", nlohmann::json::object()}};
  const std::string text = ddpd::io::DumpIndented(value);
  CHECK(nlohmann::json::parse(text) == value);
  CHECK(text ==
        "{\n  \"a\": [1.5, 0.1, null],\n  \"b\": {\n    \"c\": [\n      [1, 2],\n      [3, 4]\n    "
        "],\n"
        "    \"e\": []\n  },\n  \"o\": {},\n  \"s\": \"text\"\n}");

  TempDir tmp;
  const fs::path out = tmp.path / "paper";
  REQUIRE(Run("solve " + Config("cstr_paper.yaml") + " -q --no-timings -o " + out.string()) == 0);
  const std::string json_text = Read(out / "result.json");
  const auto lines = Lines(json_text);
  // n = 4 and m = 2: the longest line is a row of four shortest-form doubles (~100 characters);
  // the compact dump was one line of 144 KB.
  CHECK(lines.size() > 1000);
  size_t longest = 0;
  for (const auto& line : lines) longest = std::max(longest, line.size());
  CHECK(longest < 200);
  CHECK(lines[1] == "  \"config\": {");
  // The policy reader takes the indented file (simulate from it).
  CHECK(Run("simulate " + Config("cstr_paper.yaml") + " -q --set simulation.samples=1 --policy " +
            (out / "result.json").string() + " -o " + (tmp.path / "sim").string()) == 0);
}

TEST_CASE("the recorded config holds -o and --format, like --set and --no-timings") {
  TempDir tmp;
  const fs::path out = tmp.path / "elsewhere";
  REQUIRE(Run("solve " + Config("linear_delayed.yaml") + " -q --format json -o " + out.string()) ==
          0);
  CHECK(!fs::exists(out / "trajectory.csv"));
  const auto config = ReadJson(out / "result.json")["config"];
  CHECK(config["output"]["directory"] == out.string());
  CHECK(config["output"]["format"] == "json");

  const fs::path sim = tmp.path / "sim_here";
  REQUIRE(Run("solve " + Config("cstr_paper.yaml") + " -q -o " + (tmp.path / "p").string()) == 0);
  REQUIRE(Run("simulate " + Config("cstr_paper.yaml") + " -q --set simulation.samples=1 --policy " +
              (tmp.path / "p/result.json").string() + " -o " + sim.string()) == 0);
  CHECK(ReadJson(sim / "summary.json")["output"]["directory"] == sim.string());
}

TEST_CASE("quiet and verbose together (-q -v) are a usage error (exit 2), and nothing is written") {
  TempDir tmp;
  const fs::path out = tmp.path / "o";
  CHECK(Run("solve " + Config("linear_delayed.yaml") + " -q -v -o " + out.string()) == 2);
  CHECK(Run("simulate " + Config("linear_delayed.yaml") + " -v -q --policy x.json -o " +
            out.string()) == 2);
  CHECK(Run("train " + Config("train_pendulum_tiny.yaml") + " -q -v -o " +
            (tmp.path / "w.json").string()) == 2);
  CHECK(!fs::exists(out));
  CHECK(!fs::exists(tmp.path / "w.json"));
  const fs::path err = tmp.path / "err.txt";
  Run("solve " + Config("linear_delayed.yaml") + " --quiet --verbose -o " + out.string(),
      err.string());
  CHECK_THAT(Read(err), Catch::Contains("excludes"));
}

TEST_CASE(
    "an interrupt prints one line saying nothing was written, and ends the run by the signal") {
  for (int signal_number : {SIGINT, SIGTERM}) {
    TempDir tmp;
    const fs::path out = tmp.path / "fine", err = tmp.path / "stderr.txt";
    const pid_t child = ::fork();
    REQUIRE(child >= 0);
    if (child == 0) {
      ::signal(signal_number, SIG_DFL);  // not an ignored signal inherited from the test runner
      sigset_t none;
      sigemptyset(&none);
      ::sigprocmask(SIG_SETMASK, &none, nullptr);
      if (!std::freopen(err.c_str(), "w", stderr)) ::_exit(126);
      // N = 6000 at k = 100: the solve takes seconds, so the signal at 0.3 s lands inside it.
      const std::string config = Config("cstr_luus_fine.yaml"), dir = out.string();
      ::execl(DDPD_BINARY, DDPD_BINARY, "solve", config.c_str(), "-q", "--set", "horizon=6000",
              "-o", dir.c_str(), nullptr);
      ::_exit(127);
    }
    ::usleep(300 * 1000);
    ::kill(child, signal_number);
    int status = 0;
    REQUIRE(::waitpid(child, &status, 0) == child);
    REQUIRE(WIFSIGNALED(status));  // a shell reports 128 + signal: 130 for SIGINT, 143 for SIGTERM
    CHECK(WTERMSIG(status) == signal_number);
    CHECK(!fs::exists(out));
    const std::string expected = std::string("ddpd: interrupted by ") +
                                 (signal_number == SIGINT ? "SIGINT" : "SIGTERM") +
                                 "; nothing was written\n";
    CHECK(Read(err) == expected);
  }
}

TEST_CASE("a tab in the indentation is named as such, at the tab's line and column") {
  for (const std::string& text : {std::string("model:\n\ttype: cstr\n"),
                                  std::string("horizon: 5\nmodel:\n  type: cstr\n \tdt: 0.05\n")}) {
    try {
      ddpd::io::ParseProblemConfig(text, "tab.yaml");
      FAIL("accepted a tab in the indentation");
    } catch (const ddpd::io::ConfigError& e) {
      REQUIRE(e.issues().size() == 1);
      CHECK_THAT(e.issues()[0].message, Catch::Contains("YAML forbids tabs for indentation"));
      CHECK(e.issues()[0].location == (text[0] == 'm' ? "tab.yaml:2:1" : "tab.yaml:4:2"));
    }
  }
}

TEST_CASE("simulation.plant with only initial_history uses the problem's model") {
  const auto config = ddpd::io::ParseProblemConfig(
      std::string(kLinear) + "simulation:\n  plant:\n    initial_history: [[2.0], [3.0]]\n",
      "plant.yaml");
  REQUIRE(config.simulation.has_plant);
  CHECK(config.simulation.plant_model.type == "linear");
  CHECK(config.simulation.plant_model.delay_steps == 1);
  REQUIRE(config.simulation.plant_history.cols() == 2);
  CHECK(config.simulation.plant_history(0, 0) == 2.0);
  CHECK(config.simulation.plant_history(0, 1) == 3.0);

  TempDir tmp;
  cli::Write(tmp.path / "plant.yaml",
             std::string(kLinear) + "simulation:\n  plant:\n    initial_history: [[2.0], [3.0]]\n");
  REQUIRE(Run("solve " + (tmp.path / "plant.yaml").string() + " -q -o " +
              (tmp.path / "s").string()) == 0);
  REQUIRE(Run("simulate " + (tmp.path / "plant.yaml").string() + " -q --policy " +
              (tmp.path / "s/result.json").string() + " -o " + (tmp.path / "sim").string()) == 0);
  const auto rows = Lines(Read(tmp.path / "sim/samples.csv"));
  REQUIRE(rows.size() > 1);
  CHECK(Cells(rows[1])[3] == "2");  // the plant starts from its own history, x_0 = 2
}

TEST_CASE("line_search type fixed takes alpha = 0.4 when alpha is left out, as documented") {
  const auto config = ddpd::io::ParseProblemConfig(
      std::string(kLinear) + "solver: {line_search: {type: fixed}}\n", "fixed.yaml");
  CHECK(config.solver.line_search.type == ddpd::LineSearchType::kFixed);
  CHECK(config.solver.line_search.alpha == 0.4);
}
