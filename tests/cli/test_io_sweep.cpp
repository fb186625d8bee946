// SPDX-License-Identifier: BSD-3-Clause
// `ddpd sweep`: the values parser, the equivalence with separate solves (cold and --warm), the
// independence of -j, and bad inputs (exit 2, nothing written, a user's file untouched).

#include <catch2/catch.hpp>
#include <filesystem>
#include <string>
#include <vector>

#include "cli_runner.hpp"
#include "ddpd/config/config_error.hpp"
#include "ddpd/config/sweep_values.hpp"

namespace {

namespace fs = std::filesystem;
using cli::Config;
using cli::Read;
using cli::Run;
using cli::TempDir;

const char* const kFiles[] = {"result.json",     "trajectory.csv", "iterations.csv",
                              "feedforward.csv", "gains.csv",      ".ddpd-manifest"};

void RequireSameResult(const fs::path& a, const fs::path& b) {
  for (const char* file : kFiles) {
    INFO(a / file);
    REQUIRE(fs::exists(a / file));
    CHECK(Read(a / file) == Read(b / file));
  }
}

// Paper CSTR, its shipped config; three delays (k = 0, 5, 10): the history length changes.
const std::string kPaper = Config("cstr_paper.yaml");
const std::vector<std::string> kDelays = {"0", "0.25", "0.5"};

}  // namespace

TEST_CASE("sweep values: ranges are exact in decimal, also through 0 and with exponents") {
  using ddpd::io::ParseSweepValues;
  // In binary, 0.5 + 10 * (-0.05) is -2.8e-17: the last delay was refused as negative and named
  // its directory delay_-2.77555756156e-17.
  const auto down = ParseSweepValues("0.5:-0.05:0");
  REQUIRE(down.size() == 11);
  CHECK(down[1] == "0.45");
  CHECK(down.back() == "0");
  const auto long_down = ParseSweepValues("1:-0.05:0");
  REQUIRE(long_down.size() == 21);
  CHECK(long_down.back() == "0");
  CHECK(ParseSweepValues("-0.1:0.05:0.1") ==
        std::vector<std::string>{"-0.1", "-0.05", "0", "0.05", "0.1"});
  CHECK(ParseSweepValues("1e-3:1e-3:3e-3") == std::vector<std::string>{"0.001", "0.002", "0.003"});
  CHECK(ParseSweepValues("2E2:50:300") == std::vector<std::string>{"200", "250", "300"});
  CHECK(ParseSweepValues("0:0.07:0.2") == std::vector<std::string>{"0", "0.07", "0.14"});
  // More than 18 digits: the binary fallback, still with the decimal texts.
  CHECK(ParseSweepValues("0:0.1:0.3000000000000000000001") ==
        std::vector<std::string>{"0", "0.1", "0.2", "0.3"});
}

TEST_CASE("sweep values: lists, ranges with decimal texts, and what is refused") {
  using ddpd::io::ParseSweepValues;
  CHECK(ParseSweepValues("0.1,ddp,2") == std::vector<std::string>{"0.1", "ddp", "2"});
  const auto range = ParseSweepValues("0:0.05:1");
  REQUIRE(range.size() == 21);  // STOP is on the grid: (1 - 0) / 0.05 = 20 steps to 1e-9
  CHECK(range[3] == "0.15");    // not 0.15000000000000002
  CHECK(range.back() == "1");
  CHECK(ParseSweepValues("1:-0.5:0") == std::vector<std::string>{"1", "0.5", "0"});
  CHECK(ParseSweepValues("0:0.3:1") == std::vector<std::string>{"0", "0.3", "0.6", "0.9"});
  for (const char* bad : {"", "0,,1", "0:0:1", "0:1:-1", "0:a:1", "0:1", "1:2:3:4", "0,0", "a/b",
                          "..", "0:1e-9:100", "x y"})
    CHECK_THROWS_AS(ParseSweepValues(bad), ddpd::io::ConfigError);
  CHECK(ddpd::io::SweepDirectoryName("model.delay", "0.5") == "delay_0.5");
}

TEST_CASE("sweep writes for each value the bytes of a separate solve, whatever -j is") {
  TempDir tmp;
  const fs::path out = tmp.path / "sweep";
  REQUIRE(Run("sweep " + kPaper +
              " --param model.delay --values 0,0.25,0.5 -j 2 --no-timings -q -o " + out.string()) ==
          0);
  const fs::path one = tmp.path / "one";  // -j 1, moved next to it to compare
  REQUIRE(Run("sweep " + kPaper +
              " --param model.delay --values 0,0.25,0.5 -j 1 --no-timings -q -o " + out.string()) ==
          0);  // replaces the sweep's own results
  fs::rename(out, one);
  for (const auto& d : kDelays)
    REQUIRE(Run("solve " + kPaper + " -q --no-timings --set model.delay=" + d + " -o " +
                (out / ("delay_" + d)).string()) == 0);
  for (const auto& d : kDelays) RequireSameResult(out / ("delay_" + d), one / ("delay_" + d));
  const std::string csv = Read(one / "sweep.csv");
  CHECK(csv.rfind("value,status,J,iterations,time_s,directory\n0,converged,", 0) == 0);
  CHECK(csv.find("\n0.5,converged,") != std::string::npos);
  CHECK(csv.find(",,") != std::string::npos);  // --no-timings: time_s empty
}

TEST_CASE("sweep --warm equals the chain of solves each started from the previous trajectory.csv") {
  TempDir tmp;
  const fs::path out = tmp.path / "warm";
  REQUIRE(Run("sweep " + kPaper +
              " --param model.delay --values 0,0.25,0.5 --warm --no-timings -q -o " +
              out.string()) == 0);
  const fs::path swept = tmp.path / "swept";
  fs::rename(out, swept);
  std::string previous;
  for (const auto& d : kDelays) {
    const std::string start = previous.empty()
                                  ? ""
                                  : " --set initial_controls.file=" +
                                        (out / ("delay_" + previous) / "trajectory.csv").string();
    REQUIRE(Run("solve " + kPaper + " -q --no-timings --set model.delay=" + d + start + " -o " +
                (out / ("delay_" + d)).string()) == 0);
    previous = d;
  }
  for (const auto& d : kDelays) RequireSameResult(out / ("delay_" + d), swept / ("delay_" + d));
}

TEST_CASE("sweep refuses bad keys, values and outputs with exit 2 and writes nothing") {
  TempDir tmp;
  const fs::path out = tmp.path / "out";
  const std::string base = "sweep " + kPaper + " -q -o " + out.string();
  const fs::path err = tmp.path / "stderr.txt";
  CHECK(Run(base + " --param model.dealy --values 0,0.5", err.string()) == 2);
  CHECK(Read(err).find("unknown key; did you mean 'delay'") != std::string::npos);
  CHECK(Run(base + " --param model.delay --values 0,-0.33", err.string()) ==
        2);  // a negative delay
  CHECK(Read(err).find("--values -0.33 (--param model.delay)") != std::string::npos);
  CHECK(Run(base + " --param model.delay --values 0:0:1") == 2);
  CHECK(Run(base + " --param model.delay --values 0,0") == 2);
  CHECK(Run(base + " --param model..delay --values 0") == 2);
  CHECK(Run(base + " --param output.directory --values a") == 2);
  CHECK(Run(base + " --param model.delay --values 0 --warm --format json") == 2);
  CHECK(!fs::exists(out));  // none of them wrote anything

  // A user's file where a value's result would go, or DIR a file: refused, left as it was.
  fs::create_directories(out / "delay_0.5");
  cli::Write(out / "delay_0.5" / "notes.txt", "mine");
  CHECK(Run(base + " --param model.delay --values 0,0.5") == 2);
  CHECK(Read(out / "delay_0.5" / "notes.txt") == "mine");
  CHECK(!fs::exists(out / "delay_0"));
  cli::Write(out / "sweep.csv", "mine");  // a sweep.csv that is not a sweep table
  CHECK(Run(base + " --param model.delay --values 0") == 2);
  CHECK(Read(out / "sweep.csv") == "mine");
  const fs::path file = tmp.path / "file";
  cli::Write(file, "mine");
  CHECK(Run("sweep " + kPaper + " -q -o " + file.string() + " --param model.delay --values 0") ==
        2);
  CHECK(Read(file) == "mine");
}

namespace {

// The records of an RFC 4180 CSV: quoted fields may hold ',', '"' (doubled) and line breaks.
std::vector<std::vector<std::string>> ParseCsv(const std::string& text) {
  std::vector<std::vector<std::string>> records(1, std::vector<std::string>(1));
  bool quoted = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    std::string& field = records.back().back();
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"')
        field += '"', ++i;
      else if (c == '"')
        quoted = false;
      else
        field += c;
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      records.back().emplace_back();
    } else if (c == '\n') {
      records.emplace_back(1);
    } else {
      field += c;
    }
  }
  if (records.back() == std::vector<std::string>(1)) records.pop_back();  // the final line break
  return records;
}

}  // namespace

TEST_CASE("sweep.csv quotes a directory with a comma, a quote or a line break (RFC 4180)") {
  // The directory column was written bare: a comma in the path added a column, a line break a
  // row.
  const std::string kName =
      GENERATE(std::string("with,comma"), std::string("with \"quote\", comma"),
               std::string("with\nline break"));
  TempDir tmp;
  const fs::path out = tmp.path / kName;
  REQUIRE(Run("sweep " + kPaper + " --param model.delay --values 0,0.25 --no-timings -q -o '" +
              out.string() + "'") == 0);
  const auto records = ParseCsv(Read(out / "sweep.csv"));
  REQUIRE(records.size() == 3);
  CHECK(records[0] ==
        std::vector<std::string>{"value", "status", "J", "iterations", "time_s", "directory"});
  for (std::size_t r = 1; r < records.size(); ++r) {
    INFO(Read(out / "sweep.csv"));
    REQUIRE(records[r].size() == 6);
    CHECK(records[r][0] == kDelays[r - 1]);
    CHECK(records[r][5] == (out / ("delay_" + kDelays[r - 1])).string());
    CHECK(fs::exists(fs::path(records[r][5]) / "result.json"));
  }
}
