#include "server/worker_pool.h"

#include <algorithm>
#include <thread>
#include <utility>

#if defined(__SANITIZE_THREAD__)
#define GEODESIC_TSAN_ANNOTATIONS 1
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer)
#define GEODESIC_TSAN_ANNOTATIONS 1
#endif
#endif
#ifdef GEODESIC_TSAN_ANNOTATIONS
extern "C" void __tsan_acquire(void* address);
extern "C" void __tsan_release(void* address);
#endif

namespace geodesic::service {
namespace {

// A submitted task on its way to a TBB worker. TBB's task queue orders the submitting thread's
// writes before the worker's reads, but inside libtbb, which ThreadSanitizer does not see (the
// Debian build is not instrumented), so every task would be reported as a race. Under TSan each
// copy of the job announces its own address once constructed and the worker acquires it before
// reading anything: the same happens-before edge, stated to TSan. Nothing otherwise.
class Handoff {
 public:
  Handoff() { Publish(); }
  Handoff(const Handoff&) { Publish(); }
  Handoff& operator=(const Handoff&) = delete;
  // On the worker, before the task's captures are read.
  void Receive() const {
#ifdef GEODESIC_TSAN_ANNOTATIONS
    __tsan_acquire(const_cast<Handoff*>(this));
#endif
  }

 private:
  void Publish() {
#ifdef GEODESIC_TSAN_ANNOTATIONS
    __tsan_release(this);
#endif
  }
};

}  // namespace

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
  // The handoff is captured last: gcc and clang construct captures in order.
  arena_.enqueue([this, task = std::move(task), handoff = Handoff()] {
    handoff.Receive();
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
