// SPDX-License-Identifier: BSD-3-Clause
// Delays that vary, as a user meets them: the shipped heated pipe (a transport delay Vp / w
// with the flow w a control) solves to convergence with no warning, and a delay that leaves
// [0, max_delay] is clamped and counted in the warnings of stderr and result.json.

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>
#include <string>

#include "cli_runner.hpp"

namespace {

using cli::Read;
using cli::TempDir;
using cli::Write;

TEST_CASE("the heated pipe with a flow-dependent transport delay converges without warnings") {
  TempDir tmp;
  const std::string err = (tmp.path / "err.txt").string();
  REQUIRE(cli::Run("solve " + cli::Config("heated_pipe_varying_delay.yaml") +
                       " -q --no-timings -o " + (tmp.path / "out").string(),
                   err) == 0);
  const auto result = nlohmann::json::parse(Read(tmp.path / "out/result.json"));
  CHECK(result["summary"]["status"] == "converged");
  CHECK(result["summary"]["warnings"].empty());
  CHECK(result["problem"]["delay_steps"] == 51);  // 2.5 s / 0.05 and the cubic's extra slot
  CHECK(result["config"]["model"]["max_delay"] == 2.5);
  CHECK(result["config"]["model"]["delay_interpolation"] == "cubic");
  // The flow's limits hold the delay in [0.615, 2.46] s: its window is never left.
  CHECK(Read(err).find("clamped") == std::string::npos);
}

TEST_CASE("a varying delay outside [0, max_delay] is clamped and counted in the warnings") {
  TempDir tmp;
  // tau = 0.07 + t: 1.4 + i steps at step i, beyond max_delay = 0.5 s = 10 steps from i = 9 on,
  // so at 11 of the 20 steps.
  Write(tmp.path / "config.yaml", R"(model:
  type: ode
  dt: 0.05
  max_delay: 0.5
  states: [x, v]
  controls: [u]
  equations:
    x: v
    v: -delay(x, 0.07 + t) + u
initial_state: [1, 0]
horizon: 20
cost: {state_weight: 1, control_weight: 0.1, terminal_weight: 1}
)");
  const std::string err = (tmp.path / "err.txt").string();
  REQUIRE(cli::Run("solve " + (tmp.path / "config.yaml").string() + " -q --no-timings -o " +
                       (tmp.path / "out").string(),
                   err) == 0);
  const std::string warning =
      "the delay delay(x, 0.07 + t) in the equation of v left [0, max_delay] (10 steps) at 11 of "
      "20 steps of the returned trajectory and was clamped there (raise model.max_delay or bound "
      "what the delay depends on)";
  CHECK(Read(err).find("warning: " + warning) != std::string::npos);
  const auto result = nlohmann::json::parse(Read(tmp.path / "out/result.json"));
  REQUIRE(result["summary"]["warnings"].size() == 1);
  CHECK(result["summary"]["warnings"][0] == warning);
  CHECK(result["summary"]["status"] == "converged");
}

}  // namespace
