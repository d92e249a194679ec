#include "formats/parallel.h"

#include <condition_variable>
#include <cstdint>

namespace bingrasp {

int ResolveThreads(int threads) {
  if (threads > 0) return threads;
  const unsigned n = std::thread::hardware_concurrency();
  return n > 0 ? static_cast<int>(n) : 1;
}

namespace parallel_detail {
namespace {

// A process-wide set of helper threads, started on first use and reused by every
// ParallelFor.
class WorkerPool {
 public:
  static WorkerPool& Get() {
    static WorkerPool* pool = new WorkerPool();  // never destroyed: workers idle at exit
    return *pool;
  }
  bool TryRun(int helpers, const std::function<void()>& job) {
    if (InWorker()) return false;
    std::unique_lock<std::mutex> busy(run_mutex_, std::try_to_lock);
    if (!busy.owns_lock()) return false;
    std::unique_lock<std::mutex> lock(mutex_);
    while (static_cast<int>(workers_.size()) < helpers) {
      const int id = static_cast<int>(workers_.size());
      std::thread t([this, id] { Loop(id); });
      t.detach();
      workers_.push_back(id);
    }
    job_ = &job;
    active_ = helpers;
    pending_ = helpers;
    ++generation_;
    start_.notify_all();
    lock.unlock();
    InWorker() = true;  // a ParallelFor nested in the caller's share runs without the pool
    job();
    InWorker() = false;
    lock.lock();
    done_.wait(lock, [&] { return pending_ == 0; });
    job_ = nullptr;
    return true;
  }

 private:
  static bool& InWorker() {
    thread_local bool in_worker = false;
    return in_worker;
  }
  void Loop(int id) {
    InWorker() = true;
    uint64_t seen = 0;
    std::unique_lock<std::mutex> lock(mutex_);
    for (;;) {
      start_.wait(lock, [&] { return generation_ != seen; });
      seen = generation_;
      if (id >= active_) continue;
      const std::function<void()>* job = job_;
      lock.unlock();
      (*job)();
      lock.lock();
      if (--pending_ == 0) done_.notify_all();
    }
  }

  std::mutex run_mutex_, mutex_;
  std::condition_variable start_, done_;
  std::vector<int> workers_;
  const std::function<void()>* job_ = nullptr;
  int active_ = 0, pending_ = 0;
  uint64_t generation_ = 0;
};

}  // namespace

bool TryRunOnPool(int helpers, const std::function<void()>& job) {
  return WorkerPool::Get().TryRun(helpers, job);
}

}  // namespace parallel_detail

void ParallelRows(int rows, int threads, const std::function<void(int, int)>& body) {
  constexpr int kChunk = 4;
  const int chunks = (rows + kChunk - 1) / kChunk;
  ParallelFor(chunks, threads, [&](int c) { body(c * kChunk, std::min(rows, (c + 1) * kChunk)); });
}

}  // namespace bingrasp
