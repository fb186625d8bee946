// SPDX-License-Identifier: BSD-3-Clause
// Inputs as the commands see them: every file a config reaches (weights files, the plants they
// record, initial controls) is refused as an output, and a system failure while reading an
// input (no file descriptor left) is exit 1, not a bad input (2).

#include <sys/wait.h>

#include <catch2/catch.hpp>
#include <string>
#include <vector>

#include "cli_runner.hpp"
#include "skip.hpp"

namespace {

namespace fs = std::filesystem;
using cli::Read;
using cli::TempDir;
using cli::Write;

struct Outcome {
  int code;
  std::string err;
};

// `PREFIX ddpd ARGS` in directory cwd: its exit code and stderr.
Outcome RunIn(const fs::path& cwd, const std::string& args, const std::string& prefix = "") {
  const fs::path err = cwd / "stderr.txt";
  const std::string command = "cd '" + cwd.string() + "' && " + prefix + std::string(DDPD_BINARY) +
                              " " + args + " >/dev/null 2>'" + err.string() + "'";
  const int status = std::system(command.c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, Read(err)};
}

const std::string kTrain =
    "observation: {type: state}\n"
    "data: {trajectories: 4, steps: 20}\n"
    "network: {units: 40, delay_steps: 1}\n"
    "training: {epochs: 1}\n";

std::string SolveConfig(const std::string& weights) {
  return "model: {type: rnn, weights: " + weights +
         "}\n"
         "horizon: 5\n"
         "cost: {state_weight: 1, control_weight: 1, terminal_weight: 0}\n"
         "solver: {max_iterations: 2}\n";
}

// A scratch directory holding the shipped pendulum network as plant/W.json and a network
// N.json trained on it, which records the plant {type: rnn, weights: plant/W.json}.
struct Networks {
  TempDir tmp;
  fs::path dir = tmp.path;
  Networks() {
    fs::create_directories(dir / "plant");
    fs::copy_file(fs::path(cli::kSource) / "data/pendulum_rnn.json", dir / "plant/W.json");
    Write(dir / "train.yaml", "plant: {type: rnn, weights: plant/W.json}\n" + kTrain);
    REQUIRE(RunIn(dir, "train train.yaml -q -o N.json").code == 0);
    REQUIRE(Read(dir / "N.json").find("\"weights\": \"plant/W.json\"") != std::string::npos);
  }
};

// Refused with exit 2, naming the input, and the input is unchanged.
void CheckRefused(const Outcome& run, const fs::path& input, const std::string& before,
                  const std::string& named) {
  CHECK(run.code == 2);
  CHECK(run.err.find("would replace the " + named) != std::string::npos);
  CHECK(Read(input) == before);
}

}  // namespace

TEST_CASE("train -o refuses every input reachable from its config") {
  Networks n;
  const std::string plant = Read(n.dir / "plant/W.json");
  // The plant's own weights file (this replaced the plant's network).
  CheckRefused(RunIn(n.dir, "train train.yaml -q -o plant/W.json"), n.dir / "plant/W.json", plant,
               "plant weights file plant/W.json");
  // The weights file of the plant recorded in the plant's weights file.
  Write(n.dir / "train2.yaml", "plant: {type: rnn, weights: N.json}\n" + kTrain);
  CheckRefused(RunIn(n.dir, "train train2.yaml -q -o plant/W.json"), n.dir / "plant/W.json", plant,
               "weights file of the plant recorded in N.json plant/W.json");
  const std::string network = Read(n.dir / "N.json");
  CheckRefused(RunIn(n.dir, "train train2.yaml -q -o ./N.json"), n.dir / "N.json", network,
               "plant weights file N.json");
  // Elsewhere is fine.
  CHECK(RunIn(n.dir, "train train2.yaml -q -o other.json").code == 0);
}

TEST_CASE("solve and simulate -o refuse every input reachable from the config") {
  Networks n;
  const std::string plant = Read(n.dir / "plant/W.json");
  Write(n.dir / "solve.yaml", SolveConfig("N.json"));
  // The model's own weights file, the plant recorded in it, and an initial controls file.
  CheckRefused(RunIn(n.dir, "solve solve.yaml -q -o plant"), n.dir / "plant/W.json", plant,
               "weights file of the plant recorded in N.json plant/W.json");
  Write(n.dir / "plant/u.csv", "u1\n0\n0\n0\n0\n0\n");
  Write(n.dir / "solve_w.yaml", SolveConfig("plant/W.json"));
  CheckRefused(RunIn(n.dir, "solve solve_w.yaml -q -o plant"), n.dir / "plant/W.json", plant,
               "weights file plant/W.json");
  Write(n.dir / "solve_u.yaml", SolveConfig("N.json") + "initial_controls: {file: plant/u.csv}\n");
  CheckRefused(RunIn(n.dir, "solve solve_u.yaml -q -o plant"), n.dir / "plant/u.csv",
               Read(n.dir / "plant/u.csv"), "initial controls file plant/u.csv");
  // A simulation plant's weights file and the plant it records.
  REQUIRE(RunIn(n.dir, "solve solve.yaml -q -o solved").code == 0);
  Write(n.dir / "sim.yaml", SolveConfig("N.json") +
                                "simulation: {samples: 1, plant: {model: {type: rnn, weights: "
                                "N.json}, initial_state: at_rest}}\n");
  CheckRefused(RunIn(n.dir, "simulate sim.yaml -q --policy solved/result.json -o plant"),
               n.dir / "plant/W.json", plant,
               "weights file of the plant recorded in N.json plant/W.json");
  CHECK(RunIn(n.dir, "solve solve.yaml -q -o elsewhere").code == 0);
}

TEST_CASE("no file descriptor left to read an input is an I/O failure (exit 1), not a bad input") {
  // A dynamically linked ddpd needs descriptors to load its libraries: the case needs the
  // static build (DDPD_STATIC) and prlimit.
  if (std::system(("prlimit --nofile=3 " + std::string(DDPD_BINARY) + " --version >/dev/null 2>&1")
                      .c_str()) != 0)
    DDPD_SKIP("prlimit cannot run ddpd with 3 file descriptors here (not a static build?)");
  TempDir tmp;
  Write(tmp.path / "train.yaml", "plant: {type: pendulum}\n" + kTrain);
  const std::string config = cli::Config("cstr_paper.yaml");
  // 0, 1 and 2 are open: the first file the process opens, the config, finds none left.
  for (const std::string& args : std::vector<std::string>{
           "solve " + config + " -q -o out", "check " + config + " -q",
           "train train.yaml -q -o w.json", "mpc " + config + " -q -o out",
           "sweep " + config + " -q --param model.delay --values 0.25 -o out"}) {
    INFO(args);
    const Outcome run = RunIn(tmp.path, args, "prlimit --nofile=3 ");
    CHECK(run.code == 1);
    CHECK(run.err.find("Too many open files") != std::string::npos);
    CHECK(!fs::exists(tmp.path / "out"));
  }
  // A config that is missing is still the input's fault.
  CHECK(RunIn(tmp.path, "solve missing.yaml -q -o out", "prlimit --nofile=64 ").code == 2);
}
