// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The one fan-out onto threads (Monte Carlo and MPC samples, the trainer's shards, the sweep's
// values). Two promises every caller needs: every worker runs exactly once, even when the
// system refuses a thread (its worker then runs on the calling thread, so a split that depends
// on the worker number, like the trainer's, is unchanged and no work is lost); and no
// exception escapes a thread (that is std::terminate) nor skips a join (a joinable
// std::thread's destructor terminates too): the first one thrown is rethrown on the calling
// thread once every thread has been joined.

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace ddpd {

inline int HardwareThreads() {
  return static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

// How many workers share `items` pieces of work when `requested` were asked for (0 or less:
// one per hardware thread): never more than there are items, never fewer than one.
inline int WorkerCount(int requested, int items) {
  return std::max(1, std::min(requested > 0 ? requested : HardwareThreads(), items));
}

namespace parallel_detail {

class FirstFailure {
 public:
  void Keep(std::exception_ptr error) {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (!first_) first_ = error;
    failed_ = true;
  }
  bool failed() const { return failed_; }
  void RethrowIfAny() const {
    if (first_) std::rethrow_exception(first_);
  }

 private:
  std::mutex mutex_;
  std::exception_ptr first_;
  std::atomic<bool> failed_{false};
};

template <class Worker>
void RunWorkers(int workers, Worker& worker, FirstFailure& failure) {
  auto guarded = [&](int w) noexcept {
    try {
      worker(w);
    } catch (...) {
      failure.Keep(std::current_exception());
    }
  };
  std::vector<std::thread> pool;
  std::vector<int> refused;
  try {
    pool.reserve(static_cast<size_t>(std::max(0, workers - 1)));
    refused.reserve(static_cast<size_t>(std::max(0, workers - 1)));
  } catch (const std::bad_alloc&) {
    for (int w = 0; w < workers; ++w) guarded(w);
    return;
  }
  for (int w = 1; w < workers; ++w) {
    try {
      pool.emplace_back(guarded, w);
    } catch (const std::exception&) {  // std::system_error: run here instead
      refused.push_back(w);
    }
  }
  // Worker 0 last: a worker 0 that waits for the others' results (the sweep's writer) then
  // still gets them when no thread could be started.
  for (const int w : refused) guarded(w);
  guarded(0);
  for (auto& thread : pool) thread.join();
}

}  // namespace parallel_detail

// Calls worker(w) once for each w in [0, workers): worker 0 on the calling thread, after every
// worker whose thread the system refused; the others on threads of their own.
template <class Worker>
void RunWorkers(int workers, Worker&& worker) {
  parallel_detail::FirstFailure failure;
  parallel_detail::RunWorkers(workers, worker, failure);
  failure.RethrowIfAny();
}

// Hands the indices 0..count-1 out one at a time, in increasing order, to `workers` workers.
// make_worker(w) runs once on worker w's own thread (workspaces made there are that thread's)
// and returns the function that worker calls with each index it takes. After an exception no
// further index is handed out.
template <class MakeWorker>
void ParallelFor(int count, int workers, MakeWorker&& make_worker) {
  std::atomic<int> next{0};
  parallel_detail::FirstFailure failure;
  auto worker = [&](int w) {
    auto run = make_worker(w);
    for (int i; !failure.failed() && (i = next++) < count;) run(i);
  };
  parallel_detail::RunWorkers(workers, worker, failure);
  failure.RethrowIfAny();
}

}  // namespace ddpd
