// SPDX-License-Identifier: BSD-3-Clause
// Memory and time before any estimate: the memory estimate against the peak resident set of a
// real `ddpd solve` for every model type, `ddpd check`'s own estimate and --max-memory, and huge
// models (10^5 controls or parameters, thousands of states) refused or handled quickly. Every
// child runs under an address-space limit (ulimit -v), so a regression fails here instead of
// taking the machine's memory.

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <regex>
#include <string>
#include <utility>

#include "cli_runner.hpp"
#include "skip.hpp"

namespace {

constexpr double kMiB = 1024.0 * 1024.0;

struct Child {
  int code = -1;       // exit code, -1 if it did not exit
  double peak = 0;     // bytes: its maximum resident set (ru_maxrss)
  double seconds = 0;  // wall time
  std::string stderr_text;
};

// `ddpd ARGS` in the source directory (configs name data/ relative to it), under a 4 GB
// address-space limit (3 GB where it must fail fast), its own rusage by wait4.
Child RunDdpd(const std::string& args, const cli::TempDir& tmp, long limit_kb = 4000000) {
  const std::string err = (tmp.path / "stderr.txt").string();
  // The soft limit only, and best effort: a lower hard limit of the caller's stays in force.
  const std::string command = "cd '" + cli::kSource + "' && { ulimit -S -v " +
                              std::to_string(limit_kb) + " 2>/dev/null; exec " + DDPD_BINARY + " " +
                              args + " >/dev/null 2>'" + err + "'; }";
  const auto start = std::chrono::steady_clock::now();
  const pid_t pid = ::fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    ::execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  int status = 0;
  struct rusage usage {};
  REQUIRE(::wait4(pid, &status, 0, &usage) == pid);
  Child c;
  c.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  c.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  c.peak = static_cast<double>(usage.ru_maxrss) * 1024.0;  // Linux: kilobytes
  c.stderr_text = cli::Read(err);
  return c;
}

// The estimate a refused run prints: "would need about 1.23 GiB of memory".
double EstimateOf(const std::string& message) {
  std::smatch match;
  REQUIRE(std::regex_search(message, match,
                            std::regex("would need about ([0-9.]+) (B|KiB|MiB|GiB|TiB)")));
  const std::string unit = match[2];
  const double scale = unit == "B"     ? 1
                       : unit == "KiB" ? 1024.0
                       : unit == "MiB" ? kMiB
                       : unit == "GiB" ? 1024.0 * kMiB
                                       : 1024.0 * 1024.0 * kMiB;
  return std::stod(match[1]) * scale;
}

}  // namespace

TEST_CASE("the solve memory estimate covers the measured peak of every model type") {
  if (kUnderAddressSanitizer) DDPD_SKIP("under AddressSanitizer the resident set is its shadow's");
  // Horizons of a few hundred MB at most and a few seconds each (one iteration: the solver's
  // buffers are all allocated by its constructor, so further iterations add nothing; the
  // outputs are written as usual). linear_delayed grows over a long horizon, so it starts at
  // rest.
  struct Case {
    const char* config;
    int horizon;
    const char* extra;
  };
  const Case cases[] = {
      {"cstr_paper.yaml", 100000, ""},
      {"linear_delayed.yaml", 200000, "--set initial_state=[0,0]"},
      {"pendulum_swingup.yaml", 200000, ""},
      {"pendulum_rnn_swingup.yaml", 10000, ""},
      {"cartpole_swingup.yaml", 100000, ""},
      {"cstr_paper_expression.yaml", 100000, ""},
      {"linear_delayed_discrete.yaml", 200000, "--set initial_state=[0,0]"},
  };
  for (const Case& c : cases) {
    SECTION(c.config) {
      cli::TempDir tmp;
      const auto measure = [&](int horizon) {
        const std::string args = "solve configs/" + std::string(c.config) +
                                 " --set horizon=" + std::to_string(horizon) + " " + c.extra +
                                 " -o " + (tmp.path / "out").string();
        const Child refused = RunDdpd(args + " --max-memory 1", tmp);
        REQUIRE(refused.code == 2);
        const Child run = RunDdpd(args + " --set solver.max_iterations=1 -q", tmp);
        INFO(run.stderr_text);
        // 5: written, ended at the iteration limit (one iteration is all the measure needs).
        REQUIRE((run.code == 0 || run.code == 5));
        return std::make_pair(EstimateOf(refused.stderr_text), run);
      };
      const auto [estimate, run] = measure(c.horizon);
      const auto [half_estimate, half_run] = measure(c.horizon / 2);
      INFO(c.config << ": estimate " << estimate / kMiB << " MiB, peak " << run.peak / kMiB
                    << " MiB, " << run.seconds << " s; at N/2 " << half_estimate / kMiB
                    << " MiB and " << half_run.peak / kMiB << " MiB");
      // The estimate counts the process itself (64 MiB of its baseline) beside every buffer, so
      // it must not fall below the whole peak; and it must stay useful: at most twice the peak
      // plus that baseline.
      CHECK(estimate >= run.peak);
      CHECK(estimate <= 2 * run.peak + 64 * kMiB);
      // Memory grows linearly in N: the estimate's growth must cover the peak's, or a long
      // enough horizon runs past it (the baseline hides a shortfall per step at these N).
      CHECK(estimate - half_estimate >= run.peak - half_run.peak);
    }
  }
}

TEST_CASE("ddpd check estimates its memory before allocating and honours the limits") {
  if (kUnderAddressSanitizer) DDPD_SKIP("under AddressSanitizer: no address-space limit");
  cli::TempDir tmp;
  // The paper CSTR with k = 20000: the cost's window Hessians are 80004 x 80004 (51 GB each).
  const std::string huge =
      "model: {type: cstr, dt: 0.05, delay: 1000}\n"
      "initial_state: [0.15, -0.03, 0.1, 0.0]\nhorizon: 20\n"
      "cost: {state_weight: 1, control_weight: [0.1, 0.2], terminal_weight: [1, 1, 1, 1]}\n";
  const std::string config = (tmp.path / "c.yaml").string();
  SECTION("over the default budget") {
    cli::Write(config, huge);
    const Child c = RunDdpd("check " + config + " -q", tmp, 3000000);
    INFO(c.stderr_text);
    CHECK(c.code == 2);
    CHECK_THAT(c.stderr_text, Catch::Contains("this derivative check would need about"));
    CHECK_THAT(c.stderr_text, Catch::Contains("k = 20000"));
    CHECK_THAT(c.stderr_text, Catch::Contains("nothing was allocated"));
    CHECK(c.seconds < 10);
  }
  // k = 500: about 0.3 GB, within the default budget.
  const std::string moderate =
      huge.substr(0, huge.find("delay: 1000")) + "delay: 25" + huge.substr(huge.find("}\n"));
  SECTION("--max-memory") {
    cli::Write(config, moderate);
    const Child c = RunDdpd("check " + config + " -q --max-memory 10M", tmp);
    INFO(c.stderr_text);
    CHECK(c.code == 2);
    CHECK_THAT(c.stderr_text, Catch::Contains("more than the limit of 10 MiB (--max-memory)"));
    const Child bad = RunDdpd("check " + config + " -q --max-memory lots", tmp);
    CHECK(bad.code == 2);
    CHECK_THAT(bad.stderr_text, Catch::Contains("--max-memory lots"));
  }
  SECTION("limits.memory") {
    cli::Write(config, moderate + "limits: {memory: 10M}\n");
    const Child c = RunDdpd("check " + config + " -q", tmp);
    INFO(c.stderr_text);
    CHECK(c.code == 2);
    CHECK_THAT(c.stderr_text, Catch::Contains("(limits.memory)"));
  }
  SECTION("the estimate covers the check's peak") {
    cli::Write(config, moderate);
    const Child refused = RunDdpd("check " + config + " -q --max-memory 1", tmp);
    REQUIRE(refused.code == 2);
    const double estimate = EstimateOf(refused.stderr_text);
    const Child c = RunDdpd("check " + config + " -q --points 0", tmp);
    INFO("estimate " << estimate / kMiB << " MiB, peak " << c.peak / kMiB << " MiB\n"
                     << c.stderr_text);
    CHECK(c.code == 0);
    CHECK(estimate >= c.peak);
    CHECK(estimate <= 2 * c.peak + 64 * kMiB);
  }
}

namespace {

std::string Names(const std::string& prefix, int count) {
  std::string text;
  for (int i = 0; i < count; ++i) text += (i ? ", " : "") + prefix + std::to_string(i);
  return text;
}

}  // namespace

TEST_CASE("huge expression models are refused or handled within seconds and bounded memory") {
  if (kUnderAddressSanitizer) DDPD_SKIP("under AddressSanitizer: no address-space limit");
  cli::TempDir tmp;
  const std::string config = (tmp.path / "c.yaml").string(), out = (tmp.path / "o").string();
  SECTION("10^5 controls: compiled sparsely, then refused by the estimate") {
    // The compiler's dense tables were 10^5 x 10^5 (40 GB).
    cli::Write(config, "model:\n  type: discrete\n  states: [x]\n  controls: [" +
                           Names("u", 100000) +
                           "]\n  equations:\n    x: x + u0\ninitial_state: [0]\nhorizon: 2\n"
                           "cost: {type: expression, stage: x^2 + u0^2, terminal: x^2}\n");
    const Child c = RunDdpd("solve " + config + " -q -o " + out, tmp, 3000000);
    INFO(c.stderr_text);
    CHECK(c.code == 2);
    CHECK_THAT(c.stderr_text, Catch::Contains("this solve would need about"));
    CHECK_THAT(c.stderr_text, Catch::Contains("m = 100000"));
    CHECK(c.seconds < 15);
    CHECK(c.peak < 1024 * kMiB);
  }
  SECTION("10^5 parameters: linear name checks") {
    std::string parameters;
    for (int i = 0; i < 100000; ++i) parameters += (i ? ", p" : "p") + std::to_string(i) + ": 1";
    cli::Write(config,
               "model:\n  type: discrete\n  states: [x]\n  controls: [u]\n"
               "  parameters: {" +
                   parameters +
                   "}\n  equations:\n    x: 0.5*x + p99999*u\ninitial_state: [1]\n"
                   "horizon: 5\ncost: {state_weight: 1, control_weight: 1, "
                   "terminal_weight: 1}\n");
    const Child c = RunDdpd("solve " + config + " -q -o " + out, tmp);
    INFO(c.stderr_text);
    CHECK(c.code == 0);
    CHECK(c.seconds < 10);  // 16 to 47 s of quadratic name checks before, 2 s now
  }
  SECTION("4000 trivial states with scalar weights: no dense eigendecomposition") {
    // Both 4000 x 4000 weights were decomposed (36 s) before the compile budget refused the
    // model; a scalar weight is checked by its sign.
    std::string equations;
    for (int i = 0; i < 4000; ++i)
      equations += "    x" + std::to_string(i) + ": x" + std::to_string(i) + "\n";
    std::string zeros = "0";
    for (int i = 1; i < 4000; ++i) zeros += ", 0";
    cli::Write(config, "model:\n  type: discrete\n  states: [" + Names("x", 4000) +
                           "]\n  controls: [u]\n  equations:\n" + equations + "initial_state: [" +
                           zeros +
                           "]\nhorizon: 2\ncost: {state_weight: 1, control_weight: 1, "
                           "terminal_weight: 1}\n");
    const Child c = RunDdpd("solve " + config + " -q -o " + out, tmp);
    INFO(c.stderr_text);
    CHECK(c.code == 2);
    CHECK_THAT(c.stderr_text, Catch::Contains("operations to build"));
    CHECK(c.seconds < 15);
  }
}
