// The one way granserve's batch code runs independent tasks on several
// threads: parallel_for hands out the indices 0..n-1 one at a time to
// `threads` workers (the caller's thread is one of them), so tasks of very
// different lengths still keep every core busy. Results go to slots the
// body owns (index k writes out[k]), so the outcome does not depend on the
// number of threads. The first exception a body throws is rethrown after
// every worker stopped; the other tasks still run.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace gran {

/// `requested` if > 0, else the machine's hardware threads (at least 1).
inline int thread_count(int requested) {
  if (requested > 0) return requested;
  const unsigned hw = std::thread::hardware_concurrency();
  return hw == 0 ? 1 : static_cast<int>(hw);
}

/// Calls body(k) for k = 0..n-1 on min(threads, n) threads (threads <= 0:
/// thread_count(0)).
template <class F>
void parallel_for(std::size_t n, int threads, F&& body) {
  std::atomic<std::size_t> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto worker = [&]() {
    for (std::size_t i = next++; i < n; i = next++) {
      try {
        body(i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
      }
    }
  };
  const std::size_t t = std::max<std::size_t>(
      1, std::min<std::size_t>(static_cast<std::size_t>(thread_count(threads)), n));
  std::vector<std::thread> pool;
  for (std::size_t k = 1; k < t; ++k) pool.emplace_back(worker);
  worker();
  for (std::thread& th : pool) th.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace gran
