// SPDX-License-Identifier: BSD-3-Clause
// The fan-out onto threads (core/parallel_for.hpp) that Monte Carlo, MPC, the trainer and the
// sweep share: every index and every worker exactly once, and a worker's exception on the
// caller's thread after all threads are joined (a thread's uncaught exception would be
// std::terminate and end this test executable).

#include <atomic>
#include <catch2/catch.hpp>
#include <chrono>
#include <stdexcept>
#include <thread>
#include <vector>

#include "ddpd/core/parallel_for.hpp"

namespace ddpd {
namespace test {
namespace {

TEST_CASE("parallel_for: every index runs once", "[parallel_for]") {
  for (const int workers : {1, 2, 3, 8}) {
    const int count = 1000;
    std::vector<std::atomic<int>> runs(count);
    std::vector<std::atomic<int>> made(workers);
    ParallelFor(count, workers, [&](int w) {
      ++made[w];
      return [&](int i) { ++runs[i]; };
    });
    for (int i = 0; i < count; ++i) CHECK(runs[i] == 1);
    for (int w = 0; w < workers; ++w) CHECK(made[w] == 1);
  }
}

TEST_CASE("parallel_for: every worker runs once, worker 0 on the calling thread",
          "[parallel_for]") {
  const int workers = 5;
  std::vector<std::atomic<int>> runs(workers);
  std::thread::id first;
  RunWorkers(workers, [&](int w) {
    ++runs[w];
    if (w == 0) first = std::this_thread::get_id();
  });
  for (int w = 0; w < workers; ++w) CHECK(runs[w] == 1);
  CHECK(first == std::this_thread::get_id());
}

TEST_CASE("parallel_for: a worker's exception reaches the caller after every thread is joined",
          "[parallel_for]") {
  std::atomic<bool> slow_finished{false};
  auto worker = [&](int w) {
    if (w == 2) throw std::runtime_error("worker 2 failed");
    if (w == 1) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      slow_finished = true;
    }
  };
  CHECK_THROWS_WITH(RunWorkers(4, worker), "worker 2 failed");
  CHECK(slow_finished);
}

TEST_CASE("parallel_for: an index's exception reaches the caller, later indices are not started",
          "[parallel_for]") {
  std::atomic<int> started{0};
  auto make_worker = [&](int) {
    return [&](int i) {
      ++started;
      if (i == 0) throw std::length_error("index 0 failed");
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    };
  };
  CHECK_THROWS_AS(ParallelFor(10000, 3, make_worker), std::length_error);
  CHECK(started < 10000);
  // The same on the calling thread alone.
  CHECK_THROWS_AS(ParallelFor(5, 1, make_worker), std::length_error);
}

TEST_CASE("parallel_for: worker count", "[parallel_for]") {
  CHECK(WorkerCount(3, 10) == 3);
  CHECK(WorkerCount(30, 10) == 10);
  CHECK(WorkerCount(0, 1) == 1);
  CHECK(WorkerCount(-1, 1000000) == HardwareThreads());
  CHECK(WorkerCount(4, 0) == 1);
  CHECK(HardwareThreads() >= 1);
}

}  // namespace
}  // namespace test
}  // namespace ddpd
