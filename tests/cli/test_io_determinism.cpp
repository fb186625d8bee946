// SPDX-License-Identifier: BSD-3-Clause
// Determinism through the binary: with --no-timings (or output.timings: false) the same config
// gives byte-identical files, every file of the output compared, across runs of solve, across
// simulate's thread counts (simulation.threads 1, 2, 0 = all cores) and across train's
// (training.threads 1, 2, 0).
//
// The one field that legitimately differs between thread counts is the recorded thread count
// itself (simulate's resolved config; train's config and its "threads" record): it is an input,
// not a result. Those occurrences are counted and replaced before comparing, so any other
// difference, however small, fails.

#include <algorithm>
#include <catch2/catch.hpp>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "cli_runner.hpp"

namespace fs = std::filesystem;

namespace {

// Every regular file of a directory by name, with its bytes.
std::map<std::string, std::string> Files(const fs::path& directory) {
  std::map<std::string, std::string> files;
  for (const auto& entry : fs::directory_iterator(directory)) {
    REQUIRE(entry.is_regular_file());
    files[entry.path().filename().string()] = cli::Read(entry.path());
  }
  return files;
}

// "line L: A | B" for the first line where a and b differ, "" when they are equal: a failure
// then shows where, not two whole files.
std::string FirstDifference(const std::string& a, const std::string& b) {
  std::size_t line = 1, start = 0;
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) {
    if (a[i] != b[i]) {
      const auto end_of = [&](const std::string& s) {
        return s.find('\n', i) == std::string::npos ? s.size() : s.find('\n', i);
      };
      return "line " + std::to_string(line) + ": " + a.substr(start, end_of(a) - start) + " | " +
             b.substr(start, end_of(b) - start);
    }
    if (a[i] == '\n') ++line, start = i + 1;
  }
  return a.size() == b.size() ? ""
                              : "one is a prefix of the other, sizes " + std::to_string(a.size()) +
                                    " and " + std::to_string(b.size());
}

void CheckSameFiles(const std::map<std::string, std::string>& a,
                    const std::map<std::string, std::string>& b) {
  REQUIRE(a.size() == b.size());
  for (const auto& [name, text] : a) {
    INFO("file " << name);
    REQUIRE(b.count(name) == 1);
    CHECK(!text.empty());
    CHECK(FirstDifference(text, b.at(name)) == "");  // byte for byte
  }
}

// text with its `occurrences` "threads": N fields (pretty-printed JSON) set to "threads": -1.
std::string WithoutThreadCount(std::string text, int threads, int occurrences) {
  const std::string from = "\"threads\": " + std::to_string(threads),
                    to = "\"threads\": -1";  // still JSON
  int found = 0;
  for (auto at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size())) {
    // Not a prefix of a longer number ("threads": 1 in "threads": 16).
    const char next = at + from.size() < text.size() ? text[at + from.size()] : '\n';
    if (next >= '0' && next <= '9') continue;
    text.replace(at, from.size(), to);
    ++found;
  }
  CHECK(found == occurrences);
  return text;
}

// text with its one recorded output directory ("directory": "DIR", an input: -o) set to "OUT".
std::string WithoutDirectory(std::string text, const fs::path& directory) {
  const std::string from = "\"directory\": \"" + directory.string() + "\"",
                    to = "\"directory\": \"OUT\"";
  const auto at = text.find(from);
  CHECK(at != std::string::npos);
  CHECK(text.find(from, at + 1) == std::string::npos);
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

// cli::Run with ddpd's stderr kept: when the exit code is not 0 the failure shows what ddpd (or
// a sanitizer in the instrumented build) printed, not only the code.
int RunLogged(const std::string& args) {
  const cli::TempDir log_dir;
  const fs::path log = log_dir.path / "stderr.txt";
  const int code = cli::Run(args, log.string());
  if (code != 0)
    FAIL_CHECK("ddpd " << args << " exited with " << code << ", stderr:\n" << cli::Read(log));
  return code;
}

}  // namespace

TEST_CASE("solve --no-timings: two runs give byte-identical files, and timings are on by default") {
  cli::TempDir tmp;
  const std::string config = cli::Config("cstr_paper.yaml");
  const fs::path a = tmp.path / "a", b = tmp.path / "b", c = tmp.path / "c",
                 timed = tmp.path / "timed";
  REQUIRE(RunLogged("solve " + config + " -q --no-timings -o " + a.string()) == 0);
  REQUIRE(RunLogged("solve " + config + " -q --no-timings -o " + b.string()) == 0);
  // The config key does the same as the flag (and is recorded the same way).
  REQUIRE(RunLogged("solve " + config + " -q --set output.timings=false -o " + c.string()) == 0);
  // Each run records its own -o in config.output.directory: the one field that differs.
  auto files = Files(a), files_b = Files(b), files_c = Files(c);
  CHECK(files.size() == 6);  // result.json, the four CSVs and the .ddpd-manifest
  files["result.json"] = WithoutDirectory(files["result.json"], a);
  files_b["result.json"] = WithoutDirectory(files_b["result.json"], b);
  files_c["result.json"] = WithoutDirectory(files_c["result.json"], c);
  CheckSameFiles(files, files_b);
  CheckSameFiles(files, files_c);

  // Off: every wall-clock field is null / an empty cell, and the file format is unchanged.
  const auto result = nlohmann::json::parse(files.at("result.json"));
  CHECK(result["summary"]["solve_time_s"].is_null());
  REQUIRE(result["iterations"].size() > 1);
  for (const auto& record : result["iterations"]) CHECK(record["time_s"].is_null());
  CHECK(result["config"]["output"]["timings"] == false);
  const std::string& csv = files.at("iterations.csv");
  CHECK(csv.rfind(
            "iteration,cost,expected_reduction,actual_reduction,alpha,mu,step_norm,time_s,accepted,"
            "backward_passes,line_search_trials\n",
            0) == 0);
  CHECK(csv.find(",,1,") != std::string::npos);  // time_s empty, then accepted = 1

  // On (the default): numbers, and the rest of the run is the same.
  REQUIRE(RunLogged("solve " + config + " -q -o " + timed.string()) == 0);
  const auto with_times = nlohmann::json::parse(cli::Read(timed / "result.json"));
  CHECK(with_times["summary"]["solve_time_s"].is_number());
  CHECK(with_times["iterations"][1]["time_s"].is_number());
  CHECK(with_times["config"]["output"]["timings"] == true);
  CHECK(with_times["trajectory"] == result["trajectory"]);
  CHECK(with_times["policy"] == result["policy"]);
  CHECK(cli::Read(timed / "gains.csv") == files.at("gains.csv"));
}

TEST_CASE("simulate: byte-identical files with 1, 2 and all threads") {
  cli::TempDir tmp;
  const std::string config = cli::Config("cstr_paper.yaml");
  const fs::path policy = tmp.path / "policy";
  REQUIRE(RunLogged("solve " + config + " -q --no-timings -o " + policy.string()) == 0);
  // The paper's noise experiment (sigma = 0.01, seed 1), 40 samples: several per thread.
  std::map<int, std::map<std::string, std::string>> runs;
  for (int threads : {1, 2, 0}) {
    const fs::path out = tmp.path / ("sim" + std::to_string(threads));
    REQUIRE(RunLogged("simulate " + config + " -q --no-timings --policy " +
                      (policy / "result.json").string() +
                      " --set simulation.samples=40 --set simulation.threads=" +
                      std::to_string(threads) + " -o " + out.string()) == 0);
    runs[threads] = Files(out);
    REQUIRE(runs[threads].size() == 4);  // samples.csv, stats.csv, summary.json, .ddpd-manifest
    // The thread count is recorded once, in the resolved config.
    runs[threads]["summary.json"] = WithoutThreadCount(runs[threads]["summary.json"], threads, 1);
    runs[threads]["summary.json"] = WithoutDirectory(runs[threads]["summary.json"], out);  // its -o
  }
  CheckSameFiles(runs[1], runs[2]);
  CheckSameFiles(runs[1], runs[0]);
  // Noise was on: the samples differ from each other, so equality is not trivial.
  const auto summary = nlohmann::json::parse(runs[1]["summary.json"]);
  CHECK(summary["cost"]["std"].get<double>() > 0);
}

TEST_CASE("train --no-timings: byte-identical weights files with 1, 2 and all threads") {
  cli::TempDir tmp;
  // The tiny config, grown so that a batch has 4 shards of 64 sequences (the unit the gradient
  // is reduced over) and validation 2: 300 trajectories, 225 for training, batches of 200.
  const std::string args =
      "train " + cli::Config("train_pendulum_tiny.yaml") +
      " -q --no-timings --set data.trajectories=300 --set training.batch_size=200"
      " --set training.epochs=4";
  // Always the same output path: output.weights is recorded in the file.
  const fs::path weights = tmp.path / "w.json";
  std::map<int, std::string> runs;
  for (int threads : {1, 2, 0}) {
    REQUIRE(RunLogged(args + " --set training.threads=" + std::to_string(threads) + " -o " +
                      weights.string()) == 0);
    const std::string text = cli::Read(weights);
    // Recorded twice: the resolved config (0 = all cores) and the count used.
    if (threads == 0) {
      const auto record = nlohmann::json::parse(text)["training"];
      CHECK(record["config"]["training"]["threads"] == 0);
      runs[0] = WithoutThreadCount(WithoutThreadCount(text, 0, 1), record["threads"].get<int>(), 1);
    } else {
      runs[threads] = WithoutThreadCount(text, threads, 2);
    }
  }
  CHECK(runs[1] == runs[2]);
  CHECK(runs[1] == runs[0]);
  const auto record = nlohmann::json::parse(runs[1])["training"];
  CHECK(record["wall_time_s"].is_null());
  CHECK(record["epochs"] == 4);
  CHECK(record["train_sequences"] == 225);
}
