// SPDX-License-Identifier: BSD-3-Clause
// `ddpd sweep`: sweep.csv describes exactly the directories beside it, whatever happens to the
// run (an interrupt, a concurrent sweep, a full disk); the exit status says whether every value
// converged; --warm over the horizon; peak memory independent of the number of values.

#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "cli_runner.hpp"
#include "skip.hpp"

// kUnderAddressSanitizer (skip.hpp): the instrumented build (scripts/build_instrumented.sh) runs
// an ASan binary, 50-100x slower
// and keeping freed memory in quarantine (its resident memory follows what was allocated, not
// what is live).

namespace {

namespace fs = std::filesystem;
using cli::Config;
using cli::Read;
using cli::Run;
using cli::TempDir;

const std::string kPaper = Config("cstr_paper.yaml");

// A CSV line without quoted fields (the tests' paths have none).
std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> fields(1);
  for (const char c : line)
    if (c == ',')
      fields.emplace_back();
    else
      fields.back() += c;
  return fields;
}

// The rows of a sweep.csv, header dropped.
std::vector<std::vector<std::string>> Rows(const fs::path& csv) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(Read(csv));
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) rows.push_back(Split(line));
  return rows;
}

// Every row of DIR/sweep.csv agrees with the directory beside it: a row with a directory names
// one whose result.json has the row's status and J; a row without one is not `converged`.
void RequireTableDescribesDirectories(const fs::path& dir) {
  INFO(Read(dir / "sweep.csv"));
  for (const auto& row : Rows(dir / "sweep.csv")) {
    REQUIRE(row.size() == 6);
    if (row[5].empty()) {
      CHECK(row[1] != "converged");
      CHECK(row[2].empty());
      continue;
    }
    INFO(row[5]);
    REQUIRE(fs::exists(fs::path(row[5]) / "result.json"));
    const auto summary = nlohmann::json::parse(Read(fs::path(row[5]) / "result.json"))["summary"];
    CHECK(summary["status"].get<std::string>() == row[1]);
    CHECK(summary["final_cost"].get<double>() == std::stod(row[2]));
  }
}

// ddpd ARGS as a child process (no shell, so a signal reaches ddpd itself), stderr to err.
pid_t Spawn(const std::vector<std::string>& args, const fs::path& err = "/dev/null") {
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int null = ::open("/dev/null", O_RDWR);
    const int error = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(null, 1);
    ::dup2(error >= 0 ? error : null, 2);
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

// The exit code (128 + signal when ended by one); peak_kib: the child's peak resident memory.
int Wait(pid_t pid, long* peak_kib = nullptr) {
  int status = 0;
  rusage usage{};
  ::wait4(pid, &status, 0, &usage);
  if (peak_kib) *peak_kib = usage.ru_maxrss;
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

// Polls until done() or the deadline; whether done() held.
template <class Done>
bool WaitFor(Done&& done, std::chrono::milliseconds deadline) {
  const auto end = std::chrono::steady_clock::now() + deadline;
  while (std::chrono::steady_clock::now() < end) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return done();
}

}  // namespace

TEST_CASE("an interrupted re-run of a sweep leaves no sweep.csv of the earlier run") {
  // The table of the first run stayed while the second replaced delay_... directories, so it
  // named J values the directories no longer held.
  TempDir tmp;
  const fs::path out = tmp.path / "sweep";
  const std::vector<std::string> args = {
      "sweep",   kPaper,     "--param",
      "horizon", "--values", kUnderAddressSanitizer ? "50,3000" : "50,30000",
      "-j",      "1",        "--no-timings",
      "-q",      "-o",       out.string()};
  std::vector<std::string> first = args;
  first.insert(first.end(), {"--set", "solver.max_iterations=2"});
  const int first_code = Wait(Spawn(first));
  REQUIRE((first_code == 5 || first_code == 0));  // written; whether it converged is not the point
  RequireTableDescribesDirectories(out);
  const std::string before = Read(out / "horizon_50" / "result.json");
  // The second run changes horizon_50 first (-j 1 solves in order), then solves N = 30000 (3000
  // under ASan) for
  // long enough to be interrupted there.
  std::vector<std::string> second = args;
  second.insert(second.end(), {"--set", "solver.max_iterations=4"});
  const pid_t pid = Spawn(second);
  const bool replaced = WaitFor(
      [&] {
        const std::string now = Read(out / "horizon_50" / "result.json");
        return !now.empty() && now != before;
      },
      std::chrono::seconds(60));
  ::kill(pid, SIGINT);
  const int code = Wait(pid);
  REQUIRE(replaced);
  INFO("exit " << code);
  CHECK((code == 130 || code == 5 || code == 0));  // 5 or 0: it finished before the signal
  if (code == 130) CHECK_FALSE(fs::exists(out / "sweep.csv"));
  if (fs::exists(out / "sweep.csv")) RequireTableDescribesDirectories(out);
}

TEST_CASE("a second sweep into the same -o while one runs is refused, exit 2, naming the holder") {
  // Both ran and exited 0, and rows of sweep.csv disagreed with the result.json beside them.
  TempDir tmp;
  const fs::path out = tmp.path / "sweep", err = tmp.path / "err.txt";
  const std::vector<std::string> args = {
      "sweep",        kPaper,
      "--param",      "solver.regularization.initial",
      "--values",     "1e-6,2e-6,3e-6,4e-6,5e-6,6e-6",
      "-j",           "1",
      "--set",        kUnderAddressSanitizer ? "horizon=600" : "horizon=6000",
      "--no-timings", "-q",
      "-o",           out.string()};
  const pid_t first = Spawn(args);
  // Once a value's directory is there, the first sweep holds DIR.
  REQUIRE(WaitFor([&] { return fs::exists(out / "initial_1e-6" / "result.json"); },
                  std::chrono::seconds(60)));
  std::vector<std::string> other = args;
  other[5] = "1e-6,2e-6";
  other.insert(other.end(), {"--set", "solver.max_iterations=1"});
  const int second = Wait(Spawn(other, err));
  const int code = Wait(first);
  INFO(Read(err));
  CHECK(second == 2);
  CHECK_THAT(Read(err), Catch::Contains("is in use by another ddpd sweep (pid " +
                                        std::to_string(first) + ", holding"));
  CHECK((code == 0 || code == 5));
  RequireTableDescribesDirectories(out);
  CHECK(Rows(out / "sweep.csv").size() == 6);
  CHECK_FALSE(fs::exists(out / ".ddpd-sweep.lock"));  // removed at the end
}

TEST_CASE("the sweep lock of a killed sweep is taken over; a lock that is not a file is refused") {
  TempDir tmp;
  const fs::path out = tmp.path / "sweep", err = tmp.path / "err.txt";
  fs::create_directories(out);
  cli::Write(out / ".ddpd-sweep.lock", "999999999\n");  // no process holds it
  const std::string sweep = "sweep " + kPaper + " --param model.delay --values 0,0.5 -q -o ";
  CHECK(Run(sweep + out.string()) == 0);
  CHECK_FALSE(fs::exists(out / ".ddpd-sweep.lock"));
  RequireTableDescribesDirectories(out);
  fs::create_directory(out / ".ddpd-sweep.lock");
  CHECK(Run(sweep + out.string(), err.string()) == 2);
  CHECK_THAT(Read(err), Catch::Contains("lock file"));
  // A refused sweep into a new directory leaves nothing behind.
  const fs::path fresh = tmp.path / "fresh";
  CHECK(Run("sweep " + kPaper + " --param model.delay --values 0 -q --max-memory 1K -o " +
            (fresh / "a" / "b").string()) == 2);
  CHECK_FALSE(fs::exists(fresh));
}

TEST_CASE("a value whose directory could not be written is recorded as not_written (full disk)") {
  // With a file size limit (bash's ulimit -f, in 1024-byte blocks; SIGXFSZ ignored so that
  // write fails with EFBIG), horizon 10's files fit and horizon 100's result.json (about
  // 200 KB) does not: sweep.csv said `converged` for the value that was not written.
  TempDir tmp;
  const fs::path out = tmp.path / "sweep", err = tmp.path / "err.txt";
  const std::string command = "trap '' XFSZ; ulimit -f 100; '" + std::string(DDPD_BINARY) +
                              "' sweep '" + kPaper + "' --param horizon --values 10,100 -q -o '" +
                              out.string() + "' >/dev/null 2>'" + err.string() + "'";
  const int status = std::system(("bash -c \"" + command + "\"").c_str());
  INFO(Read(err));
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 1);  // an I/O error
  const auto rows = Rows(out / "sweep.csv");
  REQUIRE(rows.size() == 2);
  CHECK(rows[0][1] == "converged");
  CHECK(rows[0][5] == (out / "horizon_10").string());
  CHECK(rows[1][1] == "not_written");
  CHECK(rows[1][5].empty());
  CHECK_FALSE(fs::exists(out / "horizon_100"));
  RequireTableDescribesDirectories(out);
  for (const auto& entry : fs::directory_iterator(out))
    CHECK(entry.path().filename().string().find(".partial-") == std::string::npos);
}

TEST_CASE("sweep exits 5 when a value did not converge, 0 when every value converged") {
  TempDir tmp;
  const fs::path out = tmp.path / "sweep";
  const std::string base = "sweep " + kPaper + " --no-timings -q -o " + out.string();
  CHECK(Run(base + " --param solver.max_iterations --values 2,100") == 5);
  const auto rows = Rows(out / "sweep.csv");
  REQUIRE(rows.size() == 2);
  CHECK(rows[0][1] == "iteration_limit");
  CHECK(rows[1][1] == "converged");
  RequireTableDescribesDirectories(out);
  CHECK(Run(base + " --param solver.max_iterations --values 50,100") == 0);
  // A value without a finite solution is more serious than one that did not converge: 3. (From
  // u = 30, dt = 0.5 s diverges; dt = 0.05 s stops at the iteration limit.)
  CHECK(Run(base +
            " --set initial_controls=[30,30] --set model.delay=0 --set solver.max_iterations=2 "
            "--param model.dt --values 0.05,0.5") == 3);
  const auto mixed = Rows(out / "sweep.csv");
  REQUIRE(mixed.size() == 2);
  CHECK(mixed[0][1] == "iteration_limit");
  CHECK(mixed[1][1] == "no_finite_solution");
  RequireTableDescribesDirectories(out);
  // With --warm too.
  CHECK(Run(base + " --param model.delay --values 0.5,0.25 --warm --set solver.max_iterations=3") ==
        5);
}

TEST_CASE("sweep refuses --param limits.memory: the budget is the sweep's") {
  // Only the first value's limit applied.
  TempDir tmp;
  const fs::path out = tmp.path / "sweep", err = tmp.path / "err.txt";
  CHECK(Run("sweep " + kPaper + " --param limits.memory --values 1G,1K -q -o " + out.string(),
            err.string()) == 2);
  CHECK_THAT(Read(err), Catch::Contains("--param limits.memory: the memory budget is the whole "
                                        "sweep's"));
  CHECK_FALSE(fs::exists(out));
  // The budget given once applies to the sweep.
  CHECK(Run("sweep " + kPaper +
                " --param model.delay --values 0,0.5 --set limits.memory=1K -q -o " + out.string(),
            err.string()) == 2);
  CHECK_THAT(Read(err), Catch::Contains("(limits.memory)"));
  CHECK_FALSE(fs::exists(out));
}

TEST_CASE("sweep --warm over the horizon cuts or pads the previous controls") {
  // A longer or shorter horizon than the previous value's failed: "initial controls must be
  // m x N", exit 1. Now the first N controls are used, or all of them with the last repeated.
  TempDir tmp;
  const fs::path out = tmp.path / "warm", swept = tmp.path / "swept";
  REQUIRE(Run("sweep " + kPaper +
              " --param horizon --values 100,150,80 --warm --no-timings -q -o " + out.string()) ==
          0);
  const auto rows = Rows(out / "sweep.csv");
  REQUIRE(rows.size() == 3);
  for (const auto& row : rows) CHECK(row[1] == "converged");
  const auto recorded = nlohmann::json::parse(Read(out / "horizon_150" / "result.json"));
  // Recorded relative to the result directory (paths_relative_to: config_file, config.md).
  CHECK(recorded["config"]["initial_controls"]["file"].get<std::string>() ==
        "../horizon_100/trajectory.csv");
  fs::rename(out, swept);

  // 150: the 100 controls of horizon_100, the last one repeated 50 times, as a controls file.
  REQUIRE(Run("solve " + kPaper + " -q --no-timings --set horizon=100 -o " +
              (out / "horizon_100").string()) == 0);
  std::istringstream in(Read(out / "horizon_100" / "trajectory.csv"));
  std::string line, last;
  std::getline(in, line);
  std::string padded = "u1,u2\n";
  for (int i = 0; i < 100 && std::getline(in, line); ++i) {
    const auto fields = Split(line);  // i,t,x1..x4,u1,u2
    last = fields[6] + "," + fields[7];
    padded += last + "\n";
  }
  for (int i = 100; i < 150; ++i) padded += last + "\n";
  cli::Write(tmp.path / "padded.csv", padded);
  REQUIRE(Run("solve " + kPaper +
              " -q --no-timings --set horizon=150 --set initial_controls.file=" +
              (tmp.path / "padded.csv").string() + " -o " + (out / "horizon_150").string()) == 0);
  for (const char* file : {"trajectory.csv", "iterations.csv", "feedforward.csv", "gains.csv"}) {
    INFO(file);
    CHECK(Read(out / "horizon_150" / file) == Read(swept / "horizon_150" / file));
  }
  // 80: the first 80 of horizon_150's controls, which is what a solve reads from the file.
  REQUIRE(Run("solve " + kPaper + " -q --no-timings --set horizon=80 --set initial_controls.file=" +
              (out / "horizon_150" / "trajectory.csv").string() + " -o " +
              (out / "horizon_80").string()) == 0);
  for (const char* file : {"result.json", "trajectory.csv", "iterations.csv", "feedforward.csv",
                           "gains.csv", ".ddpd-manifest"}) {
    INFO(file);
    CHECK(Read(out / "horizon_80" / file) == Read(swept / "horizon_80" / file));
  }
}

TEST_CASE("sweep's peak memory does not grow with the number of values") {
  // Every value's problem and initial controls were built before the first solve and kept to
  // the end: about 2.7 MB more per value at N = 10000 (3 values: 43 MB, 24 values: 100 MB).
  // Now a value's problem is built when it is solved and freed once it is written, and at most
  // jobs + 1 values are held at once. The tolerance, 10 MB, is about one more value in flight
  // (its policy alone is m n (k + 1) N doubles = 7 MB) plus allocator slack; 21 more values
  // held to the end would be 57 MB.
  if (kUnderAddressSanitizer) {
    DDPD_SKIP(
        "under AddressSanitizer: its quarantine keeps freed memory resident (the Release run "
        "covers it)");
  }
  TempDir tmp;
  const auto peak = [&](int values) {
    std::string list;
    for (int i = 1; i <= values; ++i) list += (i > 1 ? "," : "") + std::to_string(i) + "e-6";
    long kib = 0;
    const int code = Wait(
        Spawn({"sweep", kPaper, "--param", "solver.regularization.initial", "--values", list, "-j",
               "1", "--set", "horizon=10000", "--set", "solver.max_iterations=0", "--format", "csv",
               "--no-timings", "-q", "-o", (tmp.path / std::to_string(values)).string()}),
        &kib);
    CHECK(code == 5);  // max_iterations 0: iteration_limit
    return kib;
  };
  const long few = peak(3), many = peak(24);
  INFO("peak RSS: 3 values " << few << " KiB, 24 values " << many << " KiB");
  CHECK(many < few + 10 * 1024);
}
