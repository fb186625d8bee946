// SPDX-License-Identifier: BSD-3-Clause
// Delays between time steps on the paper CSTR, through the binary: a sweep of the delay is a
// smooth increasing J whose whole delays are the results of the whole-step model; `ddpd check`
// passes on fractional delays (linear and cubic); a policy solved for one fractional delay is
// refused for another; models whose delay is whole steps only say so.

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "cli_runner.hpp"

namespace {

namespace fs = std::filesystem;
using cli::Config;
using cli::Read;
using cli::Run;
using cli::TempDir;

const std::string kPaper = Config("cstr_paper.yaml");

// J at tau = 0.50 and 0.55 s (k = 10 and 11) of configs/cstr_paper.yaml, written by the binary
// before fractional delays existed (sweep.csv and summary.final_cost print 17 significant
// digits, so equal text is equal bits).
constexpr double kWholeJ050 = 2.4433900923112546;
constexpr double kWholeJ055 = 2.7391094281492703;

struct Row {
  std::string value, status;
  double cost;
};

std::vector<Row> ReadSweep(const fs::path& csv) {
  std::istringstream in(Read(csv));
  std::string line;
  std::getline(in, line);  // header: value,status,J,iterations,time_s,directory
  std::vector<Row> rows;
  while (std::getline(in, line)) {
    std::vector<std::string> fields;
    std::stringstream fs(line);
    for (std::string f; std::getline(fs, f, ',');) fields.push_back(f);
    REQUIRE(fields.size() >= 3);
    rows.push_back({fields[0], fields[1], std::strtod(fields[2].c_str(), nullptr)});
  }
  return rows;
}

// `ddpd ARGS` run from the source directory (configs name data/... relative to it): its exit
// code, and its stdout and stderr in text.
int RunCapture(const std::string& args, const fs::path& out, std::string& text) {
  const std::string command =
      "cd '" + cli::kSource + "' && " + DDPD_BINARY + " " + args + " >'" + out.string() + "' 2>&1";
  const int status = std::system(command.c_str());
  text = Read(out);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace

TEST_CASE(
    "a sweep of the paper CSTR's delay over 0.50..0.55 s is smooth and increasing, and its "
    "whole delays give the whole-step results") {
  const std::string interpolation = GENERATE(std::string("linear"), std::string("cubic"));
  INFO(interpolation);
  TempDir tmp;
  const fs::path out = tmp.path / "sweep";
  // dt = 0.05 (cstr_paper.yaml): 0.50 and 0.55 are k = 10 and 11 steps, 0.51..0.54 between.
  REQUIRE(Run("sweep " + kPaper + " --set model.delay_interpolation=" + interpolation +
              " --param model.delay --values 0.50:0.01:0.55 -j 2 --no-timings -q -o " +
              out.string()) == 0);
  const std::vector<Row> rows = ReadSweep(out / "sweep.csv");
  REQUIRE(rows.size() == 6);
  for (const Row& r : rows) {
    INFO("delay " << r.value);
    CHECK(r.status == "converged");
  }
  // The whole delays take the whole-step model: the J of a plain solve at that delay by the same
  // binary, bit for bit, whatever the interpolation (compare_outputs.sh checks the shipped
  // configs' files byte for byte against an older binary). Against the values measured with the
  // GCC release build only to 1e-12: another compiler (the sanitizer build's clang) may round
  // differently in the last bits.
  CHECK(rows.front().value == "0.5");
  CHECK(rows.back().value == "0.55");
  const auto plain_solve = [&](const std::string& delay) {
    const fs::path dir = tmp.path / ("plain_" + delay);
    REQUIRE(Run("solve " + kPaper + " --set model.delay=" + delay + " --no-timings -q -o " +
                dir.string()) == 0);
    const std::string json = Read(dir / "result.json");
    const std::string key = "\"final_cost\": ";
    const size_t at = json.find(key);
    REQUIRE(at != std::string::npos);
    return std::stod(json.substr(at + key.size()));
  };
  CHECK(rows.front().cost == plain_solve("0.5"));
  CHECK(rows.back().cost == plain_solve("0.55"));
  CHECK(rows.front().cost == Approx(kWholeJ050).epsilon(1e-12));
  CHECK(rows.back().cost == Approx(kWholeJ055).epsilon(1e-12));

  // Increasing, and smooth. For a twice differentiable J sampled at h = 0.01 s, the second
  // difference over the first is h J''/J' + O(h^2). J varies on the scale of the delay itself
  // (~0.5 s), so |J''/J'| ~ 2 /s and the ratio ~ 0.02 at most; measured: |D2| <= 3.5e-4 D1
  // (linear), 9e-4 D1 (cubic). A step in J at a slot (as a window cost counting whole blocks would
  // make) or a kink in the interpolation gives D2 of the order of D1 itself. The bound
  // 0.02 min D1 lies between the two.
  std::vector<double> first;
  for (size_t i = 0; i + 1 < rows.size(); ++i) {
    INFO("from delay " << rows[i].value << " to " << rows[i + 1].value);
    CHECK(rows[i + 1].cost > rows[i].cost);
    first.push_back(rows[i + 1].cost - rows[i].cost);
  }
  const double smallest = *std::min_element(first.begin(), first.end());
  for (size_t i = 0; i + 1 < first.size(); ++i) {
    INFO("second difference at delay " << rows[i + 1].value << ": " << first[i + 1] - first[i]
                                       << ", first differences " << first[i] << ", "
                                       << first[i + 1]);
    CHECK(std::abs(first[i + 1] - first[i]) <= 0.02 * smallest);
  }

  // The resolved config records the interpolation where it acts (between steps) only: a whole
  // delay's result.json is what it was before fractional delays.
  CHECK(Read(out / "delay_0.5" / "result.json").find("delay_interpolation") == std::string::npos);
  CHECK(Read(out / "delay_0.52" / "result.json")
            .find("\"delay_interpolation\": \"" + interpolation + "\"") != std::string::npos);
}

TEST_CASE("ddpd check passes on the CSTR with a fractional delay, linear and cubic") {
  TempDir tmp;
  const fs::path out = tmp.path / "check.txt";
  struct Case {
    const char* sets;
    const char* window;  // k in the verdict: the oldest slot read
    const char* oldest;  // the oldest active block's row
  };
  for (const Case& c :
       {Case{"--set model.delay=0.52", "k = 11", "f_x[j=11]"},
        Case{"--set model.delay=0.52 --set model.delay_interpolation=cubic", "k = 12", "f_x[j=12]"},
        Case{"--set model.delay=0.02 --set model.delay_interpolation=cubic", "k = 2", "f_x[j=2]"},
        Case{"--set model.delay=0.02", "k = 1", "f_x[j=1]"}}) {
    INFO(c.sets);
    std::string text;
    CHECK(RunCapture("check " + kPaper + " " + c.sets, out, text) == 0);
    INFO(text);
    CHECK(text.find("blocks agree") != std::string::npos);
    CHECK(text.find(c.window) != std::string::npos);
    CHECK(text.find(c.oldest) != std::string::npos);
  }
}

TEST_CASE("a policy solved for a fractional delay is used only on that delay and interpolation") {
  TempDir tmp;
  const fs::path solved = tmp.path / "tau_0.52";
  REQUIRE(Run("solve " + kPaper + " --set model.delay=0.52 -q -o " + solved.string()) == 0);
  const std::string policy = " --policy " + (solved / "result.json").string() + " -q -o ";
  CHECK(Run("simulate " + kPaper + " --set model.delay=0.52 --set simulation.samples=2" + policy +
            (tmp.path / "same").string()) == 0);
  // 0.52 and 0.53 s have the same window (k = 11): the fingerprint must still tell them apart.
  std::string text;
  CHECK(RunCapture("simulate " + kPaper + " --set model.delay=0.53" + policy +
                       (tmp.path / "other").string(),
                   tmp.path / "err.txt", text) == 2);
  CHECK(text.find("delay = 0.52") != std::string::npos);
  CHECK(Run("simulate " + kPaper + " --set model.delay=0.52 --set model.delay_interpolation=cubic" +
            policy + (tmp.path / "cubic").string()) == 2);
}

TEST_CASE("models whose delay is whole steps only say so") {
  TempDir tmp;
  std::string text;
  CHECK(RunCapture("solve " + Config("linear_delayed.yaml") + " --set model.delay=0.52 -q -o " +
                       (tmp.path / "linear").string(),
                   tmp.path / "err.txt", text) == 2);
  CHECK(text.find("model.delay: a linear model has no delay key") != std::string::npos);
  CHECK(text.find("whole steps") != std::string::npos);
  // The network of pendulum_rnn_swingup.yaml has k = 3 lag blocks at dt = 0.02.
  CHECK(RunCapture("solve " + Config("pendulum_rnn_swingup.yaml") +
                       " --set model.delay=0.05 -q -o " + (tmp.path / "rnn").string(),
                   tmp.path / "err.txt", text) == 2);
  CHECK(text.find("whole steps only, never between them") != std::string::npos);
  CHECK_FALSE(fs::exists(tmp.path / "linear"));
  CHECK_FALSE(fs::exists(tmp.path / "rnn"));
}
