#pragma once
// Runs one worker function on the calling thread and on up to threads - 1 more, then joins them:
// the workers take items from a shared counter themselves (Monte Carlo samples, MPC samples).
// The worker must not throw (each keeps the first exception for the caller). A thread the
// system cannot start is not an error: the threads started share the work, so the results do
// not depend on how many there were.

#include <exception>
#include <thread>
#include <vector>

namespace ddpd {

template <class Worker>
void RunOnWorkerThreads(int threads, Worker& worker) {
  std::vector<std::thread> pool;
  try {
    pool.reserve(static_cast<size_t>(threads > 1 ? threads - 1 : 0));
    for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  } catch (const std::exception&) {
    // std::system_error or std::bad_alloc: fewer threads.
  }
  worker();
  for (auto& thread : pool) thread.join();
}

}  // namespace ddpd
