#pragma once
// A minimal fork-join loop over an index range for batch queries (no Python, no global state).
#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <thread>
#include <vector>

namespace rfppo {

namespace detail {
inline std::atomic<unsigned> batch_thread_limit{0};  // 0 = hardware concurrency
}  // namespace detail

/// Number of worker threads used by batch calls: the limit set by setBatchThreadCount(), or
/// the hardware concurrency (at least 1).
inline unsigned batchThreadCount() {
  const unsigned limit = detail::batch_thread_limit.load(std::memory_order_relaxed);
  if (limit > 0) return limit;
  const unsigned n = std::thread::hardware_concurrency();
  return n == 0 ? 1u : n;
}

/// Process-wide cap on batch worker threads (0 restores the hardware concurrency).
inline void setBatchThreadCount(unsigned threads) {
  detail::batch_thread_limit.store(threads, std::memory_order_relaxed);
}

/// Calls body(begin, end) on disjoint chunks of [0, count) on up to batchThreadCount()
/// threads. Small ranges (below min_per_thread per thread) run on the calling thread.
/// The first exception thrown by any chunk is rethrown on the calling thread.
template <typename Body>
void parallelFor(std::size_t count, Body&& body, std::size_t min_per_thread = 32768,
                 std::size_t max_threads = 0) {
  if (max_threads == 0) max_threads = batchThreadCount();
  const std::size_t threads =
      std::min<std::size_t>(max_threads, std::max<std::size_t>(1, count / min_per_thread));
  if (threads <= 1) {
    body(std::size_t{0}, count);
    return;
  }
  std::vector<std::thread> pool;
  std::vector<std::exception_ptr> errors(threads);
  const std::size_t chunk = (count + threads - 1) / threads;
  for (std::size_t t = 0; t < threads; ++t) {
    const std::size_t begin = t * chunk;
    const std::size_t end = std::min(count, begin + chunk);
    pool.emplace_back([&, t, begin, end] {
      try {
        body(begin, end);
      } catch (...) {
        errors[t] = std::current_exception();
      }
    });
  }
  for (auto& worker : pool) worker.join();
  for (auto& error : errors)
    if (error) std::rethrow_exception(error);
}

}  // namespace rfppo
