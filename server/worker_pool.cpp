#include "server/worker_pool.h"

#include <algorithm>
#include <thread>
#include <utility>

namespace geodesic::service {

WorkerPool::WorkerPool(int num_threads)
    : num_threads_(std::max(1, num_threads)),
      parallelism_(std::make_unique<tbb::global_control>(
          tbb::global_control::max_allowed_parallelism,
          std::max<std::size_t>(static_cast<std::size_t>(num_threads_) + 1,
                                std::thread::hardware_concurrency()))),
      // No slot is reserved for an application thread: nobody joins the arena, all work
      // arrives by enqueue and is run by TBB workers.
      arena_(num_threads_, /*reserved_for_masters=*/0) {}

WorkerPool::~WorkerPool() { WaitIdle(); }

void WorkerPool::Submit(std::function<void()> task) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ++in_flight_;
  }
  arena_.enqueue([this, task = std::move(task)] {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      ++running_;
    }
    task();
    std::lock_guard<std::mutex> lock(mutex_);
    --running_;
    if (--in_flight_ == 0) idle_.notify_all();
  });
}

void WorkerPool::WaitIdle() {
  std::unique_lock<std::mutex> lock(mutex_);
  idle_.wait(lock, [this] { return in_flight_ == 0; });
}

std::size_t WorkerPool::in_flight() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return in_flight_;
}

std::size_t WorkerPool::running() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return running_;
}

}  // namespace geodesic::service
