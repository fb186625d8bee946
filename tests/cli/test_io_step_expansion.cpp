// SPDX-License-Identifier: BSD-3-Clause
// The line search's step expansion on shipped configs with control limits, end to end: with it
// (max_alpha 4, the default, and 8) no solve ends above the J it reaches without expansion.

#include <catch2/catch.hpp>
#include <cmath>
#include <nlohmann/json.hpp>

#include "cli_runner.hpp"

namespace {

double FinalCost(const std::string& config, const std::string& max_alpha, const cli::TempDir& dir) {
  const std::string out = (dir.path / (config + ".max_alpha_" + max_alpha)).string();
  REQUIRE(cli::Run("solve " + cli::Config(config) + " -q --no-timings -o '" + out +
                   "' --set solver.line_search.max_alpha=" + max_alpha) == 0);
  return nlohmann::json::parse(cli::Read(out + "/result.json"))["summary"]["final_cost"]
      .get<double>();
}

TEST_CASE("shipped limited swing-ups keep their optimum with the expansion", "[line_search][box]") {
  // Controls sit at their limits in most iterations of these solves. Without the rule that
  // leaves a nominal with controls at a bound unexpanded, the cart-pole ended at J = 143.60
  // instead of 100.98 for max_alpha 4 and 8 (and the RNN pendulum's limited swing-up at 203.94
  // instead of 170.77 for 8: left to scripts/bench_strategy.py, its three solves take seconds
  // under the sanitizers); with it, the same J as without expansion to 1e-15 relative. 1e-12 is
  // the cost tolerance.
  const cli::TempDir dir;
  for (const std::string config : {"cartpole_swingup.yaml", "pendulum_swingup_limited.yaml"}) {
    INFO(config);
    const double off = FinalCost(config, "1", dir);
    for (const char* max_alpha : {"4", "8"}) {
      INFO("max_alpha " << max_alpha);
      const double on = FinalCost(config, max_alpha, dir);
      // Not higher; lower would be another, better local minimum.
      CHECK(on <= off + 1e-12 * std::abs(off));
    }
  }
}

}  // namespace
