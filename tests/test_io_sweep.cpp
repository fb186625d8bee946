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
  CHECK(Run(base + " --param model.delay --values 0,0.33", err.string()) ==
        2);  // 0.33 / 0.05 is no integer
  CHECK(Read(err).find("--values 0.33 (--param model.delay)") != std::string::npos);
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
