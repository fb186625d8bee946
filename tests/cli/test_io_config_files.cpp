// SPDX-License-Identifier: BSD-3-Clause
// A config's files as the commands see them.
// - The resolved config that solve, simulate, mpc and sweep record is itself a config: written
//   to a file and run again, it gives the same bytes. Its relative input paths are recorded
//   relative to the result directory (paths_relative_to: config_file), so that it finds its
//   inputs when it is read from there, from any working directory.
// - Every file a config reaches (weights files, the plants they record, initial controls) is
//   refused as an output, and a system failure while reading an input (no file descriptor
//   left) is exit 1, not a bad input (2).

#include <sys/wait.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli_runner.hpp"
#include "skip.hpp"

namespace {

namespace fs = std::filesystem;
using cli::Read;
using cli::TempDir;
using cli::Write;

// `ddpd ARGS` run in directory `cwd`; its exit code.
int RunIn(const fs::path& cwd, const std::string& args) {
  const std::string command =
      "cd '" + cwd.string() + "' && " + std::string(DDPD_BINARY) + " " + args + " >/dev/null 2>&1";
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

nlohmann::json ReadJson(const fs::path& path) { return nlohmann::json::parse(Read(path)); }

// Every file of `first` (but `except`) is in `second` with the same bytes, and no other.
void CheckSameFiles(const fs::path& first, const fs::path& second,
                    const std::string& except = "config.json") {
  std::vector<std::string> a, b;
  for (const auto& entry : fs::directory_iterator(first))
    if (entry.path().filename() != except) a.push_back(entry.path().filename().string());
  for (const auto& entry : fs::directory_iterator(second))
    b.push_back(entry.path().filename().string());
  std::sort(a.begin(), a.end());
  std::sort(b.begin(), b.end());
  CHECK(a == b);
  for (const auto& name : a) {
    INFO(name);
    CHECK(Read(first / name) == Read(second / name));
  }
}

// The shipped configs `ddpd solve` takes (the train_* configs are `ddpd train`'s).
std::vector<std::string> SolveConfigs() {
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(fs::path(cli::kSource) / "configs"))
    if (entry.path().extension() == ".yaml" &&
        entry.path().filename().string().rfind("train_", 0) != 0)
      names.push_back(entry.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

// A few iterations are enough to compare bytes; some configs end at the iteration limit, for
// which `solve` may exit 5 (not converged): both runs only have to agree.
const std::string kFast = " -q --no-timings --set solver.max_iterations=3";

bool Solved(int code) { return code == 0 || code == 5; }

}  // namespace

TEST_CASE("the resolved config of every shipped config solves to the same bytes") {
  TempDir tmp;
  const std::vector<std::string> names = SolveConfigs();
  REQUIRE(names.size() >= 15);
  for (const std::string& name : names) {
    INFO(name);
    const std::string stem = fs::path(name).stem().string();
    const fs::path out = tmp.path / stem, first = tmp.path / (stem + ".first");
    // From the source directory: the network configs name data/*.json relative to it.
    const int code = RunIn(cli::kSource, "solve configs/" + name + kFast + " -o " + out.string());
    REQUIRE(Solved(code));
    fs::rename(out, first);
    const nlohmann::json result = ReadJson(first / "result.json");
    const nlohmann::json& config = result.at("config");
    CHECK(config.at("paths_relative_to") == "config_file");
    CHECK(result.at("problem").contains("delay_steps"));  // derived values are recorded there
    Write(first / "config.json", config.dump());
    // Fed back from the result directory, from another working directory, without -o: the
    // config's own output.directory is the first run's.
    CHECK(RunIn("/", "solve " + (first / "config.json").string() + " -q --no-timings") == code);
    CheckSameFiles(first, out);
  }
}

TEST_CASE("the resolved config records relative input paths relative to the result directory") {
  TempDir tmp;
  const fs::path work = tmp.path / "work";
  fs::create_directories(work / "nets");
  fs::copy_file(fs::path(cli::kSource) / "data/pendulum_rnn.json", work / "nets/net.json");
  std::string controls = "i,u1\n";
  for (int i = 0; i < 100; ++i) controls += std::to_string(i) + ",1.0\n";
  Write(work / "u.csv", controls);
  const std::string config =
      (fs::path(cli::kSource) / "configs/pendulum_rnn_swingup.yaml").string();
  const std::string inputs =
      " --set model.weights=nets/net.json --set 'initial_controls={file: u.csv}'";
  REQUIRE(Solved(RunIn(work, "solve " + config + kFast + inputs + " -o runs/a")));
  const nlohmann::json recorded = ReadJson(work / "runs/a/result.json").at("config");
  CHECK(recorded.at("model").at("weights") == "../../nets/net.json");
  CHECK(recorded.at("initial_controls").at("file") == "../../u.csv");
  CHECK(recorded.at("output").at("directory") == "runs/a");  // as given: relative to the cwd
  // Read from the result directory, in another working directory: the same inputs are found.
  fs::rename(work / "runs/a", work / "runs/first");
  Write(work / "runs/first/config.json", recorded.dump());
  REQUIRE(Solved(RunIn(tmp.path, "solve " + (work / "runs/first/config.json").string() +
                                     " -q --no-timings -o " + (work / "runs/a").string())));
  nlohmann::json again = ReadJson(work / "runs/a/result.json");
  CHECK(again.at("config").at("model").at("weights") == "../../nets/net.json");
  CHECK(again.at("config").at("initial_controls").at("file") == "../../u.csv");
  nlohmann::json before = ReadJson(work / "runs/first/result.json");
  // Only the recorded output directory differs (given absolute this time).
  before["config"]["output"].erase("directory");
  again["config"]["output"].erase("directory");
  CHECK(before == again);
  for (const char* file : {"trajectory.csv", "gains.csv", "iterations.csv", "feedforward.csv"})
    CHECK(Read(work / "runs/first" / file) == Read(work / "runs/a" / file));
  // An absolute path is recorded the same way; one that has no directory in common with the
  // result directory but the root (the source tree against the temporary directory, here) is
  // recorded absolute.
  REQUIRE(Solved(RunIn(work, "solve " + config + kFast + " --set model.weights=" +
                                 (work / "nets/net.json").string() + " -o runs/b")));
  CHECK(ReadJson(work / "runs/b/result.json")["config"]["model"]["weights"] ==
        "../../nets/net.json");
  const std::string shipped = (fs::path(cli::kSource) / "data/pendulum_rnn.json").string();
  REQUIRE(Solved(
      RunIn(work, "solve " + config + kFast + " --set model.weights=" + shipped + " -o runs/c")));
  CHECK(ReadJson(work / "runs/c/result.json")["config"]["model"]["weights"] == shipped);
}

TEST_CASE("the configs recorded by simulate, mpc and sweep run again to the same bytes") {
  TempDir tmp;
  const fs::path src = cli::kSource;
  for (const char* name : {"cstr_paper.yaml", "pendulum_rnn_swingup.yaml"}) {
    INFO(name);
    const std::string stem = fs::path(name).stem().string();
    const fs::path solved = tmp.path / (stem + "_solve");
    REQUIRE(Solved(
        RunIn(src, "solve configs/" + std::string(name) + kFast + " -o " + solved.string())));
    const std::string policy = " --policy " + (solved / "result.json").string();
    struct Command {
      std::string verb, sets;
    };
    for (const Command& c :
         {Command{"simulate", " --set simulation.samples=2" + policy},
          Command{"mpc", " --set mpc.samples=1 --set mpc.steps=3 --set mpc.max_iterations=1"}}) {
      INFO(c.verb);
      const fs::path out = tmp.path / (stem + "_" + c.verb), first = out.string() + ".first";
      const int code =
          RunIn(src, c.verb + " configs/" + name + kFast + c.sets + " -o " + out.string());
      REQUIRE(Solved(code));
      fs::rename(out, first);
      const nlohmann::json config = ReadJson(first / "summary.json").at("config");
      Write(first / "config.json", config.dump());
      const std::string again = c.verb == "simulate" ? policy : "";
      CHECK(RunIn("/", c.verb + " " + (first / "config.json").string() + " -q --no-timings -o " +
                           out.string() + again) == code);
      CheckSameFiles(first, out);
    }
  }
  const fs::path sweep = tmp.path / "sweep";
  const int swept =
      RunIn(src, "sweep configs/cstr_paper.yaml --param model.delay --values 0.25,0.5" + kFast +
                     " -o " + sweep.string());
  REQUIRE(Solved(swept));
  const fs::path value = sweep / "delay_0.25", first = sweep / "delay_0.25.first";
  fs::rename(value, first);
  Write(first / "config.json", ReadJson(first / "result.json").at("config").dump());
  CHECK(Solved(RunIn("/", "solve " + (first / "config.json").string() + " -q --no-timings")));
  CheckSameFiles(first, value);
}

namespace {

struct Outcome {
  int code;
  std::string err;
};

// `PREFIX ddpd ARGS` in directory cwd: its exit code and stderr.
Outcome RunCaptured(const fs::path& cwd, const std::string& args, const std::string& prefix = "") {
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
    REQUIRE(RunCaptured(dir, "train train.yaml -q -o N.json").code == 0);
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
  CheckRefused(RunCaptured(n.dir, "train train.yaml -q -o plant/W.json"), n.dir / "plant/W.json",
               plant, "plant weights file plant/W.json");
  // The weights file of the plant recorded in the plant's weights file.
  Write(n.dir / "train2.yaml", "plant: {type: rnn, weights: N.json}\n" + kTrain);
  CheckRefused(RunCaptured(n.dir, "train train2.yaml -q -o plant/W.json"), n.dir / "plant/W.json",
               plant, "weights file of the plant recorded in N.json plant/W.json");
  const std::string network = Read(n.dir / "N.json");
  CheckRefused(RunCaptured(n.dir, "train train2.yaml -q -o ./N.json"), n.dir / "N.json", network,
               "plant weights file N.json");
  // Elsewhere is fine.
  CHECK(RunCaptured(n.dir, "train train2.yaml -q -o other.json").code == 0);
}

TEST_CASE("solve and simulate -o refuse every input reachable from the config") {
  Networks n;
  const std::string plant = Read(n.dir / "plant/W.json");
  Write(n.dir / "solve.yaml", SolveConfig("N.json"));
  // The model's own weights file, the plant recorded in it, and an initial controls file.
  CheckRefused(RunCaptured(n.dir, "solve solve.yaml -q -o plant"), n.dir / "plant/W.json", plant,
               "weights file of the plant recorded in N.json plant/W.json");
  Write(n.dir / "plant/u.csv", "u1\n0\n0\n0\n0\n0\n");
  Write(n.dir / "solve_w.yaml", SolveConfig("plant/W.json"));
  CheckRefused(RunCaptured(n.dir, "solve solve_w.yaml -q -o plant"), n.dir / "plant/W.json", plant,
               "weights file plant/W.json");
  Write(n.dir / "solve_u.yaml", SolveConfig("N.json") + "initial_controls: {file: plant/u.csv}\n");
  CheckRefused(RunCaptured(n.dir, "solve solve_u.yaml -q -o plant"), n.dir / "plant/u.csv",
               Read(n.dir / "plant/u.csv"), "initial controls file plant/u.csv");
  // A simulation plant's weights file and the plant it records.
  REQUIRE(Solved(RunCaptured(n.dir, "solve solve.yaml -q -o solved").code));
  Write(n.dir / "sim.yaml", SolveConfig("N.json") +
                                "simulation: {samples: 1, plant: {model: {type: rnn, weights: "
                                "N.json}, initial_state: at_rest}}\n");
  CheckRefused(RunCaptured(n.dir, "simulate sim.yaml -q --policy solved/result.json -o plant"),
               n.dir / "plant/W.json", plant,
               "weights file of the plant recorded in N.json plant/W.json");
  CHECK(Solved(RunCaptured(n.dir, "solve solve.yaml -q -o elsewhere").code));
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
    const Outcome run = RunCaptured(tmp.path, args, "prlimit --nofile=3 ");
    CHECK(run.code == 1);
    CHECK(run.err.find("Too many open files") != std::string::npos);
    CHECK(!fs::exists(tmp.path / "out"));
  }
  // A config that is missing is still the input's fault.
  CHECK(RunCaptured(tmp.path, "solve missing.yaml -q -o out", "prlimit --nofile=64 ").code == 2);
}
