// The one parallel loop of bingrasp. Every stage that splits work over threads uses
// ParallelFor (or ParallelRows on top of it), so there is one error policy and one meaning of
// "0 threads":
// - ResolveThreads(0) = all cores (std::thread::hardware_concurrency, at least 1);
// - the exception of the lowest-index item that threw is rethrown after all threads stop
//   (the first error in input order, whatever thread met an error first);
// - helper threads come from one process-wide pool, started once and reused (spawning
//   threads per stage cost their start-up and cold thread_local scratch every view).
// Items must not depend on which thread runs them: results are then the same on any count.
#pragma once

#include <algorithm>
#include <atomic>
#include <exception>
#include <functional>
#include <limits>
#include <mutex>
#include <thread>
#include <vector>

namespace bingrasp {

// `threads` > 0 as given; <= 0: all cores.
int ResolveThreads(int threads);

namespace parallel_detail {
// Runs job() on `helpers` pool threads and on the caller; returns when all are done. False
// (nothing run) if the pool is in use (another caller, or a call nested in a job).
bool TryRunOnPool(int helpers, const std::function<void()>& job);
}  // namespace parallel_detail

// Runs fn(i) for i in [0, count) on `threads` threads (<= 0: all cores). Items are handed out
// in increasing order; after an item throws no new item starts, and the exception of the
// lowest-index item that threw is rethrown here.
template <typename Fn>
void ParallelFor(int count, int threads, Fn&& fn) {
  if (count <= 0) return;
  threads = std::min(ResolveThreads(threads), count);
  if (threads <= 1) {
    for (int i = 0; i < count; ++i) fn(i);
    return;
  }
  std::atomic<int> next{0};
  std::exception_ptr error;
  int error_index = std::numeric_limits<int>::max();
  std::mutex error_mutex;
  const std::function<void()> work = [&]() {
    for (;;) {
      const int i = next.fetch_add(1);
      if (i >= count) return;
      try {
        fn(i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        // Every lower index was handed out before i, so it runs to its end and can still
        // replace this one: the error kept is the first in input order.
        if (i < error_index) {
          error_index = i;
          error = std::current_exception();
        }
        next.store(count);
      }
    }
  };
  if (!parallel_detail::TryRunOnPool(threads - 1, work)) {
    std::vector<std::thread> pool;
    for (int t = 1; t < threads; ++t) pool.emplace_back(work);
    work();
    for (auto& t : pool) t.join();
  }
  if (error) std::rethrow_exception(error);
}

// Runs body(row_begin, row_end) over [0, rows) in chunks of 4 rows (small chunks balance
// rows of very different cost, e.g. objects vs. empty floor) through ParallelFor.
void ParallelRows(int rows, int threads, const std::function<void(int, int)>& body);

}  // namespace bingrasp
