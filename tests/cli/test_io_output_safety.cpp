// SPDX-License-Identifier: BSD-3-Clause
// Output safety and resource limits, tried adversarially through the ddpd binary:
// links and odd paths, directories that are not ddpd results, outputs over inputs, files
// added during a run, concurrent writers, SIGKILL at random points, unbounded inputs, memory
// budgets. A user's file is never deleted; a run's outcome is reported as it happened.

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <catch2/catch.hpp>
#include <chrono>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "cli_runner.hpp"
#include "ddpd/config/config_error.hpp"
#include "ddpd/config/memory_estimate.hpp"
#include "skip.hpp"

// kUnderAddressSanitizer (skip.hpp): the instrumented build (scripts/build_instrumented.sh) runs
// this suite on an ASan binary, about 50-100x slower and unable to run under an address-space
// limit (its shadow memory alone reserves terabytes of it).
#include "ddpd/config/registry/problem_builder.hpp"
#include "ddpd/formats/rnn_weights_file.hpp"
#include "ddpd/output/output_directory.hpp"

namespace fs = std::filesystem;

namespace {

using cli::Config;
using cli::Read;
using cli::TempDir;
using cli::Write;

// A problem that solves in a few milliseconds.
const std::string kTiny = R"(model: {type: cstr, dt: 0.05, delay: 0.1}
initial_state: [0.15, -0.03, 0.1, 0.0]
horizon: 10
cost: {state_weight: 1, control_weight: 0.1, terminal_weight: 1}
solver: {max_iterations: 20}
)";

const std::vector<std::string> kSolveFiles = {"result.json",    "trajectory.csv",
                                              "iterations.csv", "feedforward.csv",
                                              "gains.csv",      ".ddpd-manifest"};

// A shell command with $D standing for ddpd; the exit code (-1 if it did not exit).
int Shell(std::string command, const std::string& stderr_file = "/dev/null") {
  for (auto at = command.find("$D"); at != std::string::npos; at = command.find("$D"))
    command.replace(at, 2, "'" + std::string(DDPD_BINARY) + "'");
  const int status = std::system(("(" + command + ") >/dev/null 2>'" + stderr_file + "'").c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string Q(const fs::path& path) { return "'" + path.string() + "'"; }

int Run(const std::string& args, const std::string& stderr_file = "/dev/null") {
  return cli::Run(args, stderr_file);
}

// Hidden entries that ddpd would have left beside an output (staging, old results, temporaries).
std::vector<std::string> Leftovers(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (name.find(".partial-") != std::string::npos || name.find(".old-") != std::string::npos ||
        name.find(".tmp-") != std::string::npos || name.find(".new-") != std::string::npos)
      names.push_back(name);
  }
  return names;
}

bool CompleteSolveResult(const fs::path& dir) {
  for (const auto& file : kSolveFiles)
    if (!fs::is_regular_file(dir / file) || fs::file_size(dir / file) == 0) return false;
  return true;
}

// ddpd ARGS as a child process (no shell, so a signal reaches ddpd itself); its pid.
pid_t Spawn(const std::vector<std::string>& args) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int null = ::open("/dev/null", O_RDWR);
    ::dup2(null, 1);
    ::dup2(null, 2);
    std::vector<char*> argv;
    static std::string binary = DDPD_BINARY;
    argv.push_back(binary.data());
    std::vector<std::string> copy = args;
    for (auto& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(binary.c_str(), argv.data());
    ::_exit(127);
  }
  return pid;
}

int Wait(pid_t pid) {
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

}  // namespace

// 1
TEST_CASE(
    "output through link/../name: check and writer use the same resolved path and the user's "
    "./name survives") {
  TempDir tmp;
  const fs::path cfg = tmp.path / "c.yaml";
  Write(cfg, kTiny);
  fs::create_directories(tmp.path / "runs/d");
  fs::create_directories(tmp.path / "important/sub");
  Write(tmp.path / "important/a.txt", "mine");
  Write(tmp.path / "important/sub/b.txt", "mine too");
  fs::create_directory_symlink("runs/d", tmp.path / "latest");
  REQUIRE(Shell("cd " + Q(tmp.path) + " && $D solve c.yaml -q -o latest/../important") == 0);
  // latest/.. is runs/ (the system resolves the link first): the result lands in runs/important.
  CHECK(CompleteSolveResult(tmp.path / "runs/important"));
  CHECK(Read(tmp.path / "important/a.txt") == "mine");
  CHECK(Read(tmp.path / "important/sub/b.txt") == "mine too");
  // And through a link to a user's directory the rule is applied to the real directory.
  fs::create_directory_symlink("important", tmp.path / "to_important");
  CHECK(Shell("cd " + Q(tmp.path) + " && $D solve c.yaml -q -o to_important") == 2);
  CHECK(Read(tmp.path / "important/a.txt") == "mine");
}

// 2
TEST_CASE("only an empty directory or a ddpd result (regular files on its manifest) is replaced") {
  TempDir tmp;
  const fs::path cfg = tmp.path / "c.yaml", err = tmp.path / "err.txt";
  Write(cfg, kTiny);
  auto solve = [&](const fs::path& out) {
    return Run("solve " + cfg.string() + " -q -o " + out.string(), err.string());
  };

  SECTION("a subdirectory named like a figure") {
    fs::create_directories(tmp.path / "V/thesis.png");
    Write(tmp.path / "V/thesis.png/ch1.tex", "ch1");
    CHECK(solve(tmp.path / "V") == 2);
    CHECK(Read(tmp.path / "V/thesis.png/ch1.tex") == "ch1");
  }
  SECTION("a folder of PNGs and a user's own samples.csv") {
    fs::create_directories(tmp.path / "Pictures");
    Write(tmp.path / "Pictures/holiday.png", "png");
    CHECK(solve(tmp.path / "Pictures") == 2);
    CHECK(fs::exists(tmp.path / "Pictures/holiday.png"));
    fs::create_directories(tmp.path / "mine");
    Write(tmp.path / "mine/samples.csv", "my data");
    CHECK(solve(tmp.path / "mine") == 2);
    CHECK(Read(tmp.path / "mine/samples.csv") == "my data");
    CHECK_THAT(Read(err), Catch::Contains("not a ddpd result"));
  }
  SECTION("a ddpd result with a file, a directory or a link added is not replaced") {
    const fs::path out = tmp.path / "r";
    REQUIRE(solve(out) == 0);
    REQUIRE(CompleteSolveResult(out));
    Write(out / "notes.txt", "mine");
    CHECK(solve(out) == 2);
    CHECK_THAT(Read(err), Catch::Contains("'notes.txt', which ddpd did not write"));
    fs::remove(out / "notes.txt");
    fs::create_directory(out / "figures");
    CHECK(solve(out) == 2);
    fs::remove(out / "figures");
    fs::create_symlink(cfg, out / "gains.png");
    CHECK(solve(out) == 2);
    CHECK(fs::exists(cfg));
    fs::remove(out / "gains.png");
    CHECK(solve(out) == 0);
  }
  SECTION("a figure on the manifest (as scripts/plot.py adds it) is replaced with the result") {
    const fs::path out = tmp.path / "r";
    REQUIRE(solve(out) == 0);
    Write(out / "states.png", "figure");
    std::ofstream(out / ".ddpd-manifest", std::ios::app) << "states.png\n";
    CHECK(solve(out) == 0);
    CHECK(CompleteSolveResult(out));
    CHECK_FALSE(fs::exists(out / "states.png"));
  }
  SECTION("an empty directory is used") {
    fs::create_directories(tmp.path / "empty");
    CHECK(solve(tmp.path / "empty") == 0);
    CHECK(CompleteSolveResult(tmp.path / "empty"));
  }
  CHECK(Leftovers(tmp.path).empty());
}

// 3
TEST_CASE(
    "an output directory that would replace an input (policy, config, controls file) is refused") {
  TempDir tmp;
  const fs::path cfg = tmp.path / "c.yaml", err = tmp.path / "err.txt", run = tmp.path / "run";
  Write(cfg, kTiny);
  REQUIRE(Run("solve " + cfg.string() + " -q -o " + run.string()) == 0);
  const std::string policy = Read(run / "result.json");
  CHECK(Run("simulate " + cfg.string() + " -q --policy " + (run / "result.json").string() + " -o " +
                run.string(),
            err.string()) == 2);
  CHECK_THAT(Read(err), Catch::Contains("would replace the policy"));
  CHECK(Run("simulate " + cfg.string() + " -q --policy " + (run / "result.json").string() + " -o " +
                run.string() + "/",
            err.string()) == 2);
  CHECK(Read(run / "result.json") == policy);
  CHECK(CompleteSolveResult(run));
  // A warm start from the directory being replaced.
  CHECK(Run("solve " + cfg.string() + " -q --set initial_controls.file=" +
                (run / "trajectory.csv").string() + " -o " + run.string(),
            err.string()) == 2);
  CHECK_THAT(Read(err), Catch::Contains("would replace the initial controls file"));
  // The config inside the output directory (a ddpd result that holds it cannot exist, but an
  // empty-looking path can): solve into the config's own directory.
  fs::create_directories(tmp.path / "cfgdir");
  Write(tmp.path / "cfgdir/c.yaml", kTiny);
  CHECK(Run("solve " + (tmp.path / "cfgdir/c.yaml").string() + " -q -o " +
                (tmp.path / "cfgdir").string(),
            err.string()) == 2);
  CHECK(fs::exists(tmp.path / "cfgdir/c.yaml"));
}

// 4: a run that is long enough to be stopped after its first check.
TEST_CASE(
    "a file the user adds during a run is never deleted: the check is repeated when replacing") {
  TempDir tmp;
  const fs::path out = tmp.path / "r", err = tmp.path / "err.txt";
  REQUIRE(Run("solve " + Config("cstr_paper.yaml") + " -q -o " + out.string()) == 0);
  // About 1 s of solving (k = 100, N = 2000), the file added after 150 ms. Under ASan the full
  // horizon took 95 s; N = 50 takes about 2 s there, still far longer than the 150 ms.
  std::vector<std::string> args = {"solve", Config("cstr_luus_fine.yaml"), "-q", "-o",
                                   out.string()};
  if (kUnderAddressSanitizer) args.insert(args.end(), {"--set", "horizon=50"});
  const pid_t pid = Spawn(args);
  std::this_thread::sleep_for(std::chrono::milliseconds(150));
  Write(out / "my_notes.txt", "added during the run");
  const int code = Wait(pid);
  CHECK(code == 2);  // refused, either when checking first (a slow start) or when replacing
  CHECK(Read(out / "my_notes.txt") == "added during the run");
  CHECK(fs::exists(out / "result.json"));  // the previous result is untouched
  // The new result is kept beside the target when the refusal came at the end.
  std::vector<std::string> kept;
  for (const auto& entry : fs::directory_iterator(tmp.path))
    if (entry.path().filename().string().rfind("r.new-", 0) == 0)
      kept.push_back(entry.path().filename().string());
  CHECK(kept.size() <= 1);
  for (const auto& name : kept) CHECK(CompleteSolveResult(tmp.path / name));
}

TEST_CASE(
    "WriteFilesAtomically checks again when replacing and keeps the new result beside the target") {
  TempDir tmp;
  const fs::path out = tmp.path / "r";
  ddpd::io::WriteFilesAtomically(out.string(), {{"result.json", "{}\n"}});
  Write(out / "user.txt", "mine");
  try {
    ddpd::io::WriteFilesAtomically(out.string(), {{"result.json", "{\"new\": 1}\n"}});
    FAIL("expected OutputRefused");
  } catch (const ddpd::io::OutputRefused& e) {
    const std::string kept = (tmp.path / ("r.new-" + std::to_string(::getpid()))).string();
    CHECK_THAT(std::string(e.what()), Catch::Contains("the new result is kept in " + kept));
    CHECK(Read(fs::path(kept) / "result.json") == "{\"new\": 1}\n");
  }
  CHECK(Read(out / "user.txt") == "mine");
  CHECK(Read(out / "result.json") == "{}\n");
}

// 5
TEST_CASE(
    "train -o: a large JSON is judged from a prefix, a FIFO is refused, a file created meanwhile "
    "survives") {
  TempDir tmp;
  const fs::path err = tmp.path / "err.txt";
  const std::string train = "train " + Config("train_pendulum_tiny.yaml") + " -q -o ";
  SECTION("a 300 MB JSON that is not a weights file (sparse: no disk used)") {
    const fs::path big = tmp.path / "big.json";
    Write(big, "{\"data\": [1, 2, 3");
    fs::resize_file(big, 300u << 20);
    const auto start = std::chrono::steady_clock::now();
    CHECK(Run(train + big.string(), err.string()) == 2);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    INFO("seconds: " << seconds);
    CHECK_THAT(Read(err), Catch::Contains("is not a ddpd weights file"));
    CHECK(fs::file_size(big) == 300u << 20);
  }
  SECTION("a FIFO") {
    const fs::path fifo = tmp.path / "fifo.json";
    REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
    CHECK(Shell("timeout 20 $D " + train + Q(fifo), err.string()) == 2);
    CHECK_THAT(Read(err), Catch::Contains("not a regular file"));
  }
  SECTION("a trailing slash names a directory") {
    CHECK(Run(train + (tmp.path / "wdir/").string(), err.string()) == 2);
    CHECK_THAT(Read(err), Catch::Contains("names a directory"));
    CHECK_FALSE(fs::exists(tmp.path / "wdir"));
  }
  SECTION("the config itself") {
    const fs::path cfg = tmp.path / "t.yaml";
    Write(cfg, Read(Config("train_pendulum_tiny.yaml")));
    CHECK(Run("train " + cfg.string() + " -q -o " + cfg.string(), err.string()) == 2);
    CHECK(Read(cfg) == Read(Config("train_pendulum_tiny.yaml")));
  }
  SECTION("SaveRnnWeightsFile checks again before the rename") {
    // What the end of `ddpd train` does when a user's file appeared at the path meanwhile.
    const fs::path path = tmp.path / "w.json";
    Write(path, "{\"mine\": true}\n");
    ddpd::io::RnnWeightsFile file =
        ddpd::io::LoadRnnWeightsFile(cli::kSource + "/data/pendulum_rnn.json");
    CHECK_THROWS_AS(ddpd::io::SaveRnnWeightsFile(path.string(), file), ddpd::io::OutputRefused);
    CHECK(Read(path) == "{\"mine\": true}\n");
    fs::remove(path);
    ddpd::io::SaveRnnWeightsFile(path.string(), file);
    ddpd::io::SaveRnnWeightsFile(path.string(), file);  // over its own kind
    CHECK(ddpd::io::LoadRnnWeightsFile(path.string()).weights.delay_steps ==
          file.weights.delay_steps);
  }
  CHECK(Leftovers(tmp.path).empty());
}

// 6
TEST_CASE("bench --csv never overwrites the config or a user's CSV and replaces its own CSV") {
  TempDir tmp;
  const fs::path cfg = tmp.path / "c.yaml", err = tmp.path / "err.txt",
                 csv = tmp.path / "bench.csv";
  Write(cfg, kTiny);
  CHECK(Run("bench " + cfg.string() + " --repeat 1 --csv " + cfg.string(), err.string()) == 2);
  CHECK(Read(cfg) == kTiny);
  CHECK_THAT(Read(err), Catch::Contains("would replace the config"));
  Write(tmp.path / "mine.csv", "a,b\n1,2\n");
  CHECK(Run("bench " + cfg.string() + " --repeat 1 --csv " + (tmp.path / "mine.csv").string(),
            err.string()) == 2);
  CHECK(Read(tmp.path / "mine.csv") == "a,b\n1,2\n");
  CHECK(Run("bench " + cfg.string() + " --repeat 1 --csv " + csv.string()) == 0);
  CHECK(Run("bench " + cfg.string() + " --repeat 2 --csv " + csv.string()) == 0);
  CHECK(Read(csv).rfind("run,n,m,k,N,method,backend,", 0) == 0);
  CHECK(Run("bench " + cfg.string() + " --repeat 1 --csv /dev/full", err.string()) ==
        2);  // not a regular file
  CHECK(Leftovers(tmp.path).empty());
}

TEST_CASE("bench --csv on a full disk leaves the existing CSV whole") {
  // A full disk, simulated by a file size limit (bash's ulimit -f, in 1024-byte blocks, with
  // SIGXFSZ ignored so the write fails with EFBIG instead of killing the process): the CSV of a
  // 20-solve run is larger than the limit lets a new one grow, and the old one must survive.
  TempDir tmp;
  const fs::path cfg = tmp.path / "c.yaml", err = tmp.path / "err.txt",
                 csv = tmp.path / "bench.csv";
  Write(cfg, kTiny);
  REQUIRE(Run("bench " + cfg.string() + " --repeat 20 --csv " + csv.string()) == 0);
  const std::string before = Read(csv);
  REQUIRE(before.size() > 1024);  // over one block: a rewrite cannot fit
  const std::string command = "trap '' XFSZ; ulimit -f 1; " + std::string(DDPD_BINARY) + " bench " +
                              cfg.string() + " --repeat 20 --csv " + csv.string() +
                              " >/dev/null 2>" + err.string();
  const int status = std::system(("bash -c \"" + command + "\"").c_str());
  CHECK(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 1);  // an I/O error, reported
  CHECK(Read(csv) == before);
  CHECK(Leftovers(tmp.path).empty());
}

// 7
TEST_CASE(
    "concurrent writers on one directory: all succeed, the final directory is complete, no "
    "leftovers") {
  TempDir tmp;
  const fs::path cfg = tmp.path / "c.yaml", out = tmp.path / "shared";
  Write(cfg, kTiny);
  constexpr int kWriters = 4, kRunsEach = 6;
  std::vector<pid_t> pids;
  std::vector<int> codes;
  for (int round = 0; round < kRunsEach; ++round) {
    for (int w = 0; w < kWriters; ++w)
      pids.push_back(Spawn({"solve", cfg.string(), "-q", "-o", out.string()}));
    for (pid_t pid : pids) codes.push_back(Wait(pid));
    pids.clear();
  }
  for (int code : codes) CHECK(code == 0);
  CHECK(CompleteSolveResult(out));
  CHECK(Leftovers(tmp.path).empty());
}

TEST_CASE("a reader of a result directory never finds it missing while runs replace it") {
  // The old result was moved aside and the new one renamed into place in two steps: a reader
  // polling DIR/result.json found nothing in between (a few times in 30 replacements). Now the
  // two are exchanged in one step (renameat2 RENAME_EXCHANGE).
  TempDir tmp;
  const fs::path cfg = tmp.path / "c.yaml", out = tmp.path / "r";
  Write(cfg, kTiny);
  REQUIRE(Run("solve " + cfg.string() + " -q -o " + out.string()) == 0);
  std::atomic<bool> stop{false};
  std::atomic<long> polls{0}, misses{0};
  std::thread reader([&] {
    const std::string path = (out / "result.json").string();
    while (!stop) {
      ++polls;
      if (::access(path.c_str(), F_OK) != 0) ++misses;
    }
  });
  int failures = 0;
  for (int i = 0; i < 30; ++i)
    failures += Run("solve " + cfg.string() + " -q -o " + out.string()) != 0;
  stop = true;
  reader.join();
  INFO(polls << " polls");
  CHECK(failures == 0);
  CHECK(misses == 0);
  CHECK(CompleteSolveResult(out));
  CHECK(Leftovers(tmp.path).empty());
}

TEST_CASE("SIGKILL at random points, then one more run: no leftovers and a complete result") {
  TempDir tmp;
  const fs::path cfg = tmp.path / "c.yaml", out = tmp.path / "r";
  Write(cfg, kTiny);
  REQUIRE(Run("solve " + cfg.string() + " -q -o " + out.string()) == 0);
  std::mt19937 rng(20261215);  // fixed seed: the same kill points on every run of the test
  std::uniform_int_distribution<int> delay_us(0, 40000);
  for (int k = 0; k < 12; ++k) {
    const pid_t pid = Spawn({"solve", cfg.string(), "-q", "-o", out.string()});
    std::this_thread::sleep_for(std::chrono::microseconds(delay_us(rng)));
    ::kill(pid, SIGKILL);
    Wait(pid);
  }
  // Plant what a kill between the two renames leaves: the old result moved aside, no target.
  const fs::path old = tmp.path / ".r.old-999999999";
  fs::create_directory(old);
  Write(old / ".ddpd-manifest", "ddpd output manifest 1\nresult.json\n");
  Write(old / "result.json", "{}");
  // And a user's hidden directory with a similar name but not ddpd's content: kept.
  fs::create_directory(tmp.path / ".r.partial-999999998");
  Write(tmp.path / ".r.partial-999999998/thesis.tex", "mine");
  REQUIRE(Run("solve " + cfg.string() + " -q -o " + out.string()) == 0);
  CHECK(CompleteSolveResult(out));
  CHECK_FALSE(fs::exists(old));
  CHECK(Read(tmp.path / ".r.partial-999999998/thesis.tex") == "mine");
  fs::remove_all(tmp.path / ".r.partial-999999998");
  CHECK(Leftovers(tmp.path).empty());
}

TEST_CASE(
    "an old result that cannot be removed: exit 0 with a warning, the next run cleans it up") {
  TempDir tmp;
  const fs::path cfg = tmp.path / "c.yaml", out = tmp.path / "r", err = tmp.path / "err.txt";
  Write(cfg, kTiny);
  REQUIRE(Run("solve " + cfg.string() + " -q -o " + out.string()) == 0);
  // An immutable file (chattr +i needs root and a file system that supports it): removing it
  // fails even for root, after the new result is in place.
  if (std::system(("chattr +i '" + (out / "gains.csv").string() + "' 2>/dev/null").c_str()) != 0) {
    DDPD_SKIP("chattr +i is not available here; the case is not exercised");
  }
  const int code = Run("solve " + cfg.string() + " -q -o " + out.string(), err.string());
  std::string stuck;
  for (const auto& entry : fs::directory_iterator(tmp.path))
    if (entry.path().filename().string().rfind(".r.old-", 0) == 0) stuck = entry.path().string();
  if (!stuck.empty()) std::system(("chattr -i '" + stuck + "/gains.csv'").c_str());
  CHECK(code == 0);
  CHECK_THAT(Read(err), Catch::Contains("could not be removed completely"));
  CHECK(CompleteSolveResult(out));
  REQUIRE(Run("solve " + cfg.string() + " -q -o " + out.string()) == 0);
  CHECK(Leftovers(tmp.path).empty());
}

// 8
TEST_CASE(
    "a trailing slash or '.' in the output path is normalised first and -o . is used only over a "
    "ddpd result") {
  TempDir tmp;
  const fs::path cfg = tmp.path / "c.yaml", err = tmp.path / "err.txt";
  Write(cfg, kTiny);
  const std::string in = "cd " + Q(tmp.path) + " && $D ";
  CHECK(Shell(in + "solve c.yaml -q -o out/x/") == 0);
  CHECK(CompleteSolveResult(tmp.path / "out/x"));
  CHECK(Shell(in + "solve c.yaml -q -o ./out/y/.") == 0);
  CHECK(CompleteSolveResult(tmp.path / "out/y"));
  CHECK(Shell(in + "solve c.yaml -q --set output.directory=out/z/") == 0);
  CHECK(CompleteSolveResult(tmp.path / "out/z"));
  CHECK(Shell(in + "simulate c.yaml -q --policy out/x/result.json -o sim/") == 0);
  CHECK(fs::exists(tmp.path / "sim/summary.json"));
  CHECK(Leftovers(tmp.path / "out").empty());
  CHECK(Leftovers(tmp.path).empty());
  // -o . in a directory that is not a ddpd result (even an empty one) is refused ...
  fs::create_directories(tmp.path / "here");
  CHECK(Shell("cd " + Q(tmp.path / "here") + " && $D solve ../c.yaml -q -o .", err.string()) == 2);
  CHECK_THAT(Read(err), Catch::Contains("current directory"));
  CHECK(Shell(in + "solve c.yaml -q -o .", err.string()) == 2);
  CHECK(fs::exists(cfg));
  // ... and allowed in one.
  CHECK(Shell("cd " + Q(tmp.path / "out/x") + " && $D solve ../../c.yaml -q -o .") == 0);
  CHECK(CompleteSolveResult(tmp.path / "out/x"));
  CHECK(Leftovers(tmp.path / "out").empty());
}

// 9
TEST_CASE(
    "memory estimates: the issue's cases are refused before allocating, shipped configs fit") {
  TempDir tmp;
  const fs::path err = tmp.path / "err.txt";
  const std::string paper = Config("cstr_paper.yaml");
  // An explicit budget: the same answer on any machine.
  const std::string limit = " -q --max-memory 8G -o " + (tmp.path / "o").string();
  struct Case {
    std::string args, words;
  };
  std::vector<Case> cases = {
      {"solve " + paper + " --set horizon=10000000", "driven by horizon"},
      {"solve " + paper + " --set model.dt=0.0001 --set model.delay=1 --set horizon=10",
       "k = 10000"},
      {"train " + Config("train_pendulum_tiny.yaml") +
           " --set network.units=4096 --set network.delay_steps=1000",
       "network.units"},
      {"train " + Config("train_pendulum_tiny.yaml") + " --set data.trajectories=10000000",
       "data.trajectories"},
  };
  // A linear model with k = 1e5 lags (1 x 1).
  std::string lags;
  for (int j = 0; j <= 100000; ++j) lags += j ? ", [[0]]" : "[[1]]";
  Write(tmp.path / "lags.yaml",
        "model: {type: linear, A: [" + lags +
            "], B: [[1]]}\ninitial_state: [1]\nhorizon: 10\n"
            "cost: {state_weight: 1, control_weight: 1, terminal_weight: 1}\n");
  cases.push_back({"solve " + (tmp.path / "lags.yaml").string(), "k = 100000"});
  REQUIRE(Run("solve " + paper + " -q -o " + (tmp.path / "p").string()) == 0);
  cases.push_back({"simulate " + paper + " --policy " + (tmp.path / "p/result.json").string() +
                       " --set simulation.samples=1000000",
                   "simulation.samples"});
  CHECK(Run("bench " + paper + " --set horizon=10000000 --max-memory 8G", err.string()) == 2);
  CHECK_THAT(Read(err), Catch::Contains("driven by horizon"));
  for (const auto& c : cases) {
    INFO(c.args);
    CHECK(Run(c.args + limit, err.string()) == 2);
    const std::string message = Read(err);
    INFO(message);
    CHECK_THAT(message, Catch::Contains("would need about") &&
                            Catch::Contains("more than the limit of 8 GiB (--max-memory)"));
    CHECK_THAT(message, Catch::Contains(c.words));
    CHECK_FALSE(fs::exists(tmp.path / "o"));
  }
  // limits.memory in the config, and a bad --max-memory.
  CHECK(Run("solve " + paper + " -q --set limits.memory=1M -o " + (tmp.path / "o").string(),
            err.string()) == 2);
  CHECK_THAT(Read(err), Catch::Contains("(limits.memory)"));
  CHECK(Run("solve " + paper + " -q --set limits.memory=lots -o " + (tmp.path / "o").string(),
            err.string()) == 2);
  CHECK_THAT(Read(err), Catch::Contains("limits.memory: expected a memory size"));
  CHECK(Run("solve " + paper + " -q --max-memory 12X -o " + (tmp.path / "o").string(),
            err.string()) == 2);
  CHECK(ddpd::io::ParseByteSize("1.5G") == 1.5 * (1 << 30));
  CHECK(ddpd::io::ParseByteSize("512MiB") == 512.0 * (1 << 20));
  CHECK(ddpd::io::ParseByteSize("-3") < 0);

  // Every shipped config fits in 4 GiB (half of a small 8 GiB machine: the smallest default
  // budget they are meant for).
  const double four_gib = 4.0 * (1ull << 30);
  const fs::path here = fs::current_path();
  fs::current_path(cli::kSource);  // the configs name data/pendulum_rnn.json relative to it
  for (const char* name :
       {"cstr_luus_fine.yaml", "cstr_nodelay.yaml", "cstr_paper.yaml", "cstr_paper_ilqr_fixed.yaml",
        "linear_delayed.yaml", "pendulum_rnn_swingup.yaml", "pendulum_swingup.yaml"}) {
    INFO(name);
    const auto config = ddpd::io::LoadProblemConfig(Config(name));
    const auto problem = ddpd::io::BuildProblem(config);
    CHECK(ddpd::io::EstimateSolveMemory(config, problem).bytes < four_gib);
    const auto plant = ddpd::io::BuildPlant(config);
    CHECK(ddpd::io::EstimateSimulateMemory(config, plant, problem.num_delays() + 1).bytes <
          four_gib);
  }
  for (const char* name :
       {"train_pendulum.yaml", "train_pendulum_paper.yaml", "train_pendulum_tiny.yaml"}) {
    INFO(name);
    auto config = ddpd::io::LoadTrainConfig(Config(name));
    config.training.threads = std::max(config.training.threads, 2);
    CHECK(ddpd::io::EstimateTrainMemory(config).bytes < four_gib);
  }
  fs::current_path(here);
}

// 10
TEST_CASE("simulate: a failed allocation in the sample loop exits 1 with a message, never aborts") {
  if (kUnderAddressSanitizer) {
    DDPD_SKIP(
        "under AddressSanitizer: ulimit -v cannot bound an ASan process (the Release run covers "
        "it)");
  }
  TempDir tmp;
  const fs::path err = tmp.path / "err.txt", policy = tmp.path / "p";
  REQUIRE(Run("solve " + Config("cstr_paper.yaml") + " -q -o " + policy.string()) == 0);
  // 1e6 samples need about 5 GB of sample storage; the address space is capped at 200 MB and
  // the memory check lifted, so the allocation itself fails, in the worker threads.
  const int code = Shell("ulimit -v 200000; $D simulate " + Q(Config("cstr_paper.yaml")) +
                             " -q --policy " + Q(policy / "result.json") +
                             " --set simulation.samples=1000000 --set simulation.threads=2 "
                             "--max-memory 1T -o " +
                             Q(tmp.path / "s"),
                         err.string());
  INFO(Read(err));
  CHECK(code == 1);
  CHECK_THAT(Read(err), Catch::Contains("error"));
  CHECK_FALSE(fs::exists(tmp.path / "s"));
}

// 11
TEST_CASE("unbounded inputs: devices, FIFOs and files above the cap are refused by type and size") {
  TempDir tmp;
  const fs::path err = tmp.path / "err.txt", cfg = tmp.path / "c.yaml", policy = tmp.path / "p";
  Write(cfg, kTiny);
  REQUIRE(Run("solve " + cfg.string() + " -q -o " + policy.string()) == 0);
  const std::string out = " -q -o " + (tmp.path / "o").string();
  CHECK(Run("solve /dev/zero" + out, err.string()) == 2);
  CHECK_THAT(Read(err), Catch::Contains("/dev/zero: is a character device, not a regular file"));
  CHECK(Run("train /dev/urandom" + out, err.string()) == 2);
  CHECK_THAT(Read(err), Catch::Contains("/dev/urandom: is a character device"));
  CHECK(Run("simulate " + cfg.string() + " --policy /dev/zero" + out, err.string()) == 2);
  CHECK_THAT(Read(err), Catch::Contains("--policy: is a character device"));
  CHECK(Run("solve " + cfg.string() + " --set initial_controls.file=/dev/zero" + out,
            err.string()) == 2);
  CHECK_THAT(Read(err), Catch::Contains("initial_controls.file: /dev/zero: is a character device"));
  CHECK_THAT(Read(err), !Catch::Contains("empty"));
  Write(tmp.path / "w.yaml", Read(Config("pendulum_rnn_swingup.yaml")));
  CHECK(Shell("cd " + Q(cli::kSource) + " && $D solve " + Q(tmp.path / "w.yaml") +
                  " --set model.weights=/dev/zero" + out,
              err.string()) == 2);
  CHECK_THAT(Read(err), Catch::Contains("is a character device"));
  // A FIFO config: refused at once (opening it for reading would wait for a writer).
  REQUIRE(::mkfifo((tmp.path / "fifo.yaml").c_str(), 0600) == 0);
  CHECK(Shell("timeout 20 $D solve " + Q(tmp.path / "fifo.yaml") + out, err.string()) == 2);
  CHECK_THAT(Read(err), Catch::Contains("is a FIFO"));
  // Above the 256 MiB cap (sparse files: no disk used, nothing read).
  const fs::path big = tmp.path / "big.yaml";
  Write(big, kTiny);
  fs::resize_file(big, 300u << 20);
  CHECK(Run("solve " + big.string() + out, err.string()) == 2);
  CHECK_THAT(Read(err),
             Catch::Contains("more than the cap of 268435456 bytes (256 MiB) on input files"));
  const fs::path big_csv = tmp.path / "u.csv";
  Write(big_csv, "u1,u2\n");
  fs::resize_file(big_csv, 300u << 20);
  CHECK(Run("solve " + cfg.string() + " --set initial_controls.file=" + big_csv.string() + out,
            err.string()) == 2);
  CHECK_THAT(Read(err), Catch::Contains("cap of 268435456 bytes"));
  CHECK_FALSE(fs::exists(tmp.path / "o"));
}

// 16
TEST_CASE("a config that is not YAML is quoted by at most its first line, cut to 100 characters") {
  TempDir tmp;
  const fs::path err = tmp.path / "err.txt", cfg = tmp.path / "notes.yaml";
  std::string text = "Dear diary, " + std::string(300, 'x') + "\nmy password is hunter2\n";
  for (int i = 0; i < 20000; ++i) text += "another line of a long private text file\n";
  Write(cfg, text);
  CHECK(Run("solve " + cfg.string() + " -q -o " + (tmp.path / "o").string(), err.string()) == 2);
  const std::string message = Read(err);
  INFO(message);
  CHECK_THAT(message,
             Catch::Contains("expected a mapping at the top level, found 'Dear diary, xxx"));
  CHECK_THAT(message, !Catch::Contains("hunter2"));
  CHECK(message.size() < 600);
}

TEST_CASE("an output name too long for its staging name is refused before the run, exit 2") {
  // A 250-byte name fits NAME_MAX (255), but .NAME.partial-PID does not: the system refused
  // the staging directory only after the whole solve (exit 1). The check comes first now; the
  // iteration table of -v shows that nothing was solved.
  TempDir tmp;
  const fs::path cfg = tmp.path / "c.yaml", err = tmp.path / "err.txt";
  Write(cfg, kTiny);
  const fs::path long_name = tmp.path / std::string(250, 'n');
  CHECK(Run("solve " + cfg.string() + " -v -o " + long_name.string(), err.string()) == 2);
  INFO(Read(err));
  CHECK_THAT(Read(err), Catch::Contains(long_name.string() +
                                        ": its last name is 250 bytes long; ddpd writes beside "
                                        "it as .NAME.partial-PID and renames that into place, "
                                        "which needs a NAME of at most 238 bytes"));
  CHECK_THAT(Read(err), !Catch::Contains(" iter "));
  CHECK(Run("bench " + cfg.string() + " --repeat 1 --csv " + long_name.string(), err.string()) ==
        2);
  CHECK_THAT(
      Read(err),
      Catch::Contains(
          "as .NAME.tmp-PID and renames that into place, which needs a NAME of at most 242"));
  CHECK_THAT(Read(err), !Catch::Contains("median"));
  // A component beyond NAME_MAX itself, in the middle of the path.
  const fs::path deep = tmp.path / std::string(300, 'p') / "x";
  CHECK(Run("solve " + cfg.string() + " -v -o " + deep.string(), err.string()) == 2);
  CHECK_THAT(Read(err),
             Catch::Contains(
                 "' is 300 bytes long; expected at most the file system's 255 bytes per name"));
  CHECK_THAT(Read(err), !Catch::Contains(" iter "));
  CHECK_FALSE(fs::exists(long_name));
  CHECK(Leftovers(tmp.path).empty());
  // The longest name the limit allows is written.
  const fs::path longest = tmp.path / std::string(238, 'n');
  CHECK(Run("solve " + cfg.string() + " -q -o " + longest.string()) == 0);
  CHECK(CompleteSolveResult(longest));
}

TEST_CASE(
    "out of file descriptors while checking or writing an output is an I/O error (exit 1), never a "
    "refusal") {
  // With the descriptor limit so low that opening the existing result's manifest, CSV or
  // weights file fails (EMFILE), the target was judged "not a ddpd result" and refused, exit 2.
  if (kUnderAddressSanitizer) {
    DDPD_SKIP("under AddressSanitizer: the sanitizer's own descriptors make ulimit -n meaningless");
  }
  TempDir tmp;
  const fs::path cfg = tmp.path / "c.yaml", err = tmp.path / "err.txt",
                 result = tmp.path / "result", csv = tmp.path / "bench.csv",
                 weights = tmp.path / "w.json";
  Write(cfg, kTiny);
  const std::string train =
      "train " + Q(Config("train_pendulum_tiny.yaml")) + " -q -o " + Q(weights);
  REQUIRE(Run("solve " + cfg.string() + " -q -o " + result.string()) == 0);
  REQUIRE(Run("bench " + cfg.string() + " --repeat 1 --csv " + csv.string()) == 0);
  REQUIRE(Shell("$D " + train) == 0);
  for (const std::string& command : {"solve " + Q(cfg) + " -q -o " + Q(result),
                                     "bench " + Q(cfg) + " --repeat 1 --csv " + Q(csv), train}) {
    // The descriptors a run starts with depend on its parent (ctest passes some on), so the
    // limits are scanned upwards from the one that leaves none for the config: reading an
    // input is not what this checks.
    bool failed = false;
    for (int limit = 3; limit <= 10; ++limit) {
      const int code =
          Shell("ulimit -n " + std::to_string(limit) + "; $D " + command, err.string());
      INFO(command << " under ulimit -n " << limit << ": exit " << code << "\n" << Read(err));
      if (Read(err).find("cannot open the config file") != std::string::npos) continue;
      CHECK((code == 0 || code == 1));
      if (code == 1) {
        failed = true;
        CHECK_THAT(Read(err), Catch::Contains("Too many open files"));
      }
      CHECK(CompleteSolveResult(result));
      CHECK(Read(csv).rfind("run,n,m,k,N,method,backend,", 0) == 0);
      CHECK(Read(weights).find("\"format\": \"ddpd-delayed-rnn\"") != std::string::npos);
      CHECK(Leftovers(tmp.path).empty());
    }
    INFO(command);
    CHECK(failed);  // the limit was low enough to hit
  }
}

TEST_CASE(
    "bench --csv: a dangling symbolic link is refused and kept, a missing directory refused before "
    "the run") {
  TempDir tmp;
  const fs::path cfg = tmp.path / "c.yaml", err = tmp.path / "err.txt",
                 link = tmp.path / "link.csv";
  Write(cfg, kTiny);
  fs::create_symlink(tmp.path / "missing" / "target.csv", link);
  // rename() replaced the link itself with the CSV.
  CHECK(Run("bench " + cfg.string() + " --repeat 1 --csv " + link.string(), err.string()) == 2);
  CHECK_THAT(Read(err),
             Catch::Contains(link.string() +
                             " is a symbolic link that leads nowhere; refusing to replace it"));
  CHECK(fs::is_symlink(fs::symlink_status(link)));
  CHECK(fs::read_symlink(link) == tmp.path / "missing" / "target.csv");
  // The same rule for train -o.
  CHECK(Run("train " + Config("train_pendulum_tiny.yaml") + " -q -o " + link.string(),
            err.string()) == 2);
  CHECK(fs::is_symlink(fs::symlink_status(link)));
  // A missing directory failed the write only after the whole benchmark (exit 1): these 2000
  // solves take about a minute, the refusal a fraction of a second.
  const fs::path nowhere = tmp.path / "no" / "such" / "bench.csv";
  const auto start = std::chrono::steady_clock::now();
  CHECK(Run("bench " + cfg.string() + " --repeat 2000 --set horizon=2000 --csv " + nowhere.string(),
            err.string()) == 2);
  CHECK(std::chrono::steady_clock::now() - start < std::chrono::seconds(10));
  CHECK_THAT(Read(err), Catch::Contains(nowhere.string() + ": the directory " +
                                        (tmp.path / "no" / "such").string() +
                                        " does not exist; expected an existing directory"));
  CHECK_FALSE(fs::exists(tmp.path / "no"));
  CHECK(Leftovers(tmp.path).empty());
}
