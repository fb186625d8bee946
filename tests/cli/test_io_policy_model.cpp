// SPDX-License-Identifier: BSD-3-Clause
// The model a policy was solved for (result.json's policy.model, formats/policy_file.hpp):
// ddpd simulate refuses a policy of another model than the config's problem model, naming the
// difference; the plant (simulation.plant) may differ; a file without the record still loads.

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>
#include <string>

#include "cli_runner.hpp"

namespace fs = std::filesystem;

namespace {

// Two models of the same n = 2, m = 1, k = 1: the linear example with a parameter k on u.
std::string Model(const std::string& k, const std::string& damping = "0.95") {
  return "model:\n  type: discrete\n  dt: 0.1\n  states: [x1, x2]\n  controls: [u]\n"
         "  parameters: {k: " +
         k + "}\n  equations:\n    x1: x1 + 0.1*x2\n    x2: " + damping +
         "*x2 + 0.05*lag(x1, 1) + 0.1*k*u\n"
         "initial_state: [1.0, 0.0]\nhorizon: 50\n"
         "cost: {state_weight: [1.0, 0.1], control_weight: 0.01, terminal_weight: [10, 1], "
         "window: current}\n"
         "simulation: {samples: 3, noise: 0.01}\n";
}

struct Fixture {
  cli::TempDir tmp;
  std::string a = (tmp.path / "a.yaml").string(), policy = (tmp.path / "a/result.json").string();
  Fixture() {
    cli::Write(a, Model("2"));
    REQUIRE(cli::Run("solve " + a + " -q --no-timings -o " + (tmp.path / "a").string()) == 0);
  }
  std::string Config(const std::string& name, const std::string& text) const {
    const fs::path path = tmp.path / name;
    cli::Write(path, text);
    return path.string();
  }
  // simulate CONFIG --policy POLICY: the exit code; stderr into err.
  int Simulate(const std::string& config, const std::string& with, std::string& err,
               const std::string& extra = "") const {
    const fs::path out = tmp.path / "sim", log = tmp.path / "err.txt";
    fs::remove_all(out);
    const int code = cli::Run(
        "simulate " + config + " -q --policy " + with + " -o " + out.string() + " " + extra,
        log.string());
    err = cli::Read(log);
    if (code != 0) CHECK_FALSE(fs::exists(out));  // nothing partial
    return code;
  }
};

}  // namespace

TEST_CASE_METHOD(Fixture,
                 "policy model: a policy of another model is refused, naming the difference",
                 "[policy]") {
  std::string err;
  // The same n, m, k: before the model was recorded, each of these ran (exit 0) with the
  // other model's gains.
  CHECK(Simulate(Config("b.yaml", Model("3")), policy, err) == 2);
  CHECK(err.find("policy.model: policy " + policy +
                 " was solved for a model with parameter k = 2, the config's model (at ") !=
        std::string::npos);
  CHECK(err.find(") has k = 3") != std::string::npos);
  CHECK(Simulate(Config("c.yaml", Model("2", "0.9")), policy, err) == 2);
  CHECK(err.find("with equation x2: 0.95*x2 + 0.05*lag(x1, 1) + 0.1*k*u, the config's model") !=
        std::string::npos);
  CHECK(err.find("has x2: 0.9*x2 + 0.05*lag(x1, 1) + 0.1*k*u") != std::string::npos);
  // Another type of the same sizes: only the type is named.
  CHECK(Simulate(cli::Config("linear_delayed.yaml"), policy, err) == 2);
  CHECK(err.find("with type = discrete, the config's model") != std::string::npos);
  CHECK(err.find("1 problem found") != std::string::npos);
  // A parameter changed from the command line is the config's model too.
  CHECK(Simulate(a, policy, err, "--set model.parameters.k=3") == 2);
  CHECK(err.find("parameter k = 2") != std::string::npos);
}

TEST_CASE_METHOD(Fixture, "policy model: the plant may differ, the problem model may not",
                 "[policy]") {
  std::string err;
  CHECK(Simulate(a, policy, err) == 0);
  CHECK(Simulate(a, policy, err, "--set model.parameters.k=2") == 0);  // the same value
  // B's model as the plant of A's config: not compared.
  CHECK(Simulate(a, policy, err,
                 "--set 'simulation.plant={model: {type: discrete, dt: 0.1, states: [x1, x2], "
                 "controls: [u], parameters: {k: 3}, equations: {x1: \"x1 + 0.1*x2\", x2: "
                 "\"0.95*x2 + 0.05*lag(x1, 1) + 0.1*k*u\"}}, initial_state: [1, 0]}'") == 0);
}

TEST_CASE_METHOD(Fixture, "policy model: a file without the record loads with a warning",
                 "[policy]") {
  auto result = nlohmann::json::parse(cli::Read(policy));
  REQUIRE(result["policy"]["model"]["parameters"]["k"] == 2);
  REQUIRE(result["policy"]["model"]["type"] == "discrete");
  result["policy"].erase("model");
  const std::string old = (tmp.path / "old.json").string();
  cli::Write(old, result.dump(1));
  std::string err;
  CHECK(Simulate(a, old, err) == 0);
  CHECK(err.find("warning: policy " + old + " records no model") != std::string::npos);
  CHECK(Simulate(Config("b.yaml", Model("3")), old, err) == 0);  // nothing to compare with
  result["policy"]["model"] = "discrete";
  cli::Write(old, result.dump(1));
  CHECK(Simulate(a, old, err) == 2);
  CHECK(
      err.find("policy.model: expected the model's fingerprint (an object), found \"discrete\"") !=
      std::string::npos);
}

TEST_CASE("policy model: a network is recorded by its weights' content, not their path",
          "[policy]") {
  cli::TempDir tmp;
  // The shipped network at two paths, and with one weight changed.
  const std::string weights = cli::Read(cli::kSource + "/data/pendulum_rnn.json");
  cli::Write(tmp.path / "copy.json", weights);
  auto changed = nlohmann::json::parse(weights);
  changed["input_bias"][0] = changed["input_bias"][0].get<double>() + 1e-3;
  cli::Write(tmp.path / "changed.json", changed.dump());
  std::string text = cli::Read(cli::Config("pendulum_rnn_swingup.yaml"));
  const std::string from = "weights: data/pendulum_rnn.json";
  const auto at = text.find(from);
  REQUIRE(at != std::string::npos);
  const auto config = [&](const std::string& name, const std::string& path) {
    std::string t = text;
    t.replace(at, from.size(), "weights: " + path);
    cli::Write(tmp.path / name, t);
    return (tmp.path / name).string();
  };
  const std::string shipped = config("shipped.yaml", cli::kSource + "/data/pendulum_rnn.json");
  const std::string copy = config("copy.yaml", (tmp.path / "copy.json").string());
  const std::string other = config("changed.yaml", (tmp.path / "changed.json").string());
  const fs::path a = tmp.path / "a", b = tmp.path / "b";
  for (const auto& [cfg, out] : {std::pair{shipped, a}, std::pair{copy, b}}) {
    // 5: written, ended at the iteration limit (two iterations are enough for a policy file).
    const int code = cli::Run("solve " + cfg +
                              " -q --no-timings --set solver.max_iterations=2 -o " + out.string());
    REQUIRE((code == 0 || code == 5));
  }
  const auto model = [](const fs::path& dir) {
    return nlohmann::json::parse(cli::Read(dir / "result.json"))["policy"]["model"];
  };
  // Canonical: the same model gives the same record, byte for byte, from either path.
  CHECK(model(a).dump() == model(b).dump());
  CHECK_FALSE(model(a).contains("weights"));
  CHECK(model(a)["weights_digest"].get<std::string>().rfind("fnv1a64:", 0) == 0);
  CHECK(model(a)["state_dim"] == 32);
  const std::string policy = (a / "result.json").string();
  const fs::path err = tmp.path / "err.txt";
  CHECK(cli::Run("simulate " + copy + " -q --policy " + policy + " -o " +
                 (tmp.path / "s1").string()) == 0);
  CHECK(
      cli::Run("simulate " + other + " -q --policy " + policy + " -o " + (tmp.path / "s2").string(),
               err.string()) == 2);
  CHECK(cli::Read(err).find("was solved for a model with weights_digest = " +
                            model(a)["weights_digest"].get<std::string>()) != std::string::npos);
}
