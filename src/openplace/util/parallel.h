#pragma once
#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace openplace {

// Number of worker threads to use when an option says 0 ("all cores").
int DefaultThreadCount();

// Calls fn(i) for i in [0, n) on up to `threads` threads (0 = all cores),
// handing out indices dynamically. Exceptions thrown by fn are rethrown (the
// first one) after all workers stop. Results must be written by index so the
// outcome does not depend on scheduling.
void ParallelFor(size_t n, int threads, const std::function<void(size_t)>& fn);

// A fixed team of threads for many short parallel regions (a CLIP forward
// pass has hundreds of a few hundred microseconds each, where creating threads
// per region would cost more than it saves). Between regions the workers spin
// for a short while, then sleep.
class WorkerTeam {
 public:
  explicit WorkerTeam(int threads);  // threads including the caller's; 0 = all cores
  ~WorkerTeam();
  WorkerTeam(const WorkerTeam&) = delete;
  WorkerTeam& operator=(const WorkerTeam&) = delete;

  int size() const { return size_; }
  // Calls fn(slot) for every slot in [0, size()), slot 0 on the calling
  // thread, and returns when all are done; rethrows the first exception.
  // Not reentrant: one Run at a time.
  void Run(const std::function<void(int)>& fn);
  // fn(begin, end) on size() contiguous, near-equal parts of [0, count).
  void Split(size_t count, const std::function<void(size_t, size_t)>& fn);

 private:
  void Work(int slot);
  int size_;
  std::vector<std::thread> threads_;
  const std::function<void(int)>* job_ = nullptr;
  std::atomic<uint64_t> generation_{0};
  std::atomic<int> pending_{0};
  std::atomic<bool> stop_{false};
  std::mutex mutex_;
  std::condition_variable wake_;
  std::exception_ptr error_;
};

}  // namespace openplace
