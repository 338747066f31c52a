#include "server/worker_pool.h"

#include <algorithm>
#include <thread>
#include <utility>

#include "server/tsan_annotations.h"

namespace geodesic::service {
namespace {

// What TBB carries for one submitted task: only the pool. The task itself waits in the pool's
// own queue (guarded by its mutex, which TSan sees), so TBB's task object holds no data of the
// caller's.
//
// That object (tbb::detail::d1::enqueue_task, holding a copy of this class) is still written
// by the submitting thread, constructed inside enqueue, and read by a TBB worker, in memory of
// TBB's small-object allocator that a later enqueue reuses. TBB orders both hand-overs inside
// libtbb, which ThreadSanitizer does not see (the Debian build is not instrumented), so they
// are stated to TSan:
//  - TBB runs a task only after enqueue has published it: the copy TBB holds releases its own
//    address once constructed, and the worker acquires it before reading anything;
//  - TBB hands the memory out again only after the task has returned and been destroyed: the
//    held copy's destructor (run inside enqueue_task's, after TBB's last read of the object
//    but for the trivial base destructor) releases a task-memory token, and Submit acquires
//    it before enqueue constructs the next object. One token for the process, not one per
//    block (the next block's address is not known before TBB constructs into it) nor per pool
//    (TBB's small-object allocator is shared by all arenas), so the edge is wider than TBB's:
//    a task's end happens-before every later Submit.
// Nothing is emitted outside a TSan build.
// Only its address is used.
char task_memory_token = 0;

class RunNext {
 public:
  explicit RunNext(WorkerPool* pool) : pool_(pool), held_by_tbb_(false) {}
  RunNext(const RunNext& other) : pool_(other.pool_), held_by_tbb_(true) {
    GEODESIC_TSAN_RELEASE(this);
  }
  RunNext& operator=(const RunNext&) = delete;
  ~RunNext() {
    if (held_by_tbb_) GEODESIC_TSAN_RELEASE(&task_memory_token);
  }

  void operator()() const {
    GEODESIC_TSAN_ACQUIRE(this);
    pool_->RunOne();
  }

 private:
  WorkerPool* const pool_;
  // Only the copy inside TBB's task object, not Submit's temporary, announces its end.
  const bool held_by_tbb_;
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
    queue_.push_back(std::move(task));
    ++in_flight_;
  }
  GEODESIC_TSAN_ACQUIRE(&task_memory_token);
  arena_.enqueue(RunNext(this));
}

void WorkerPool::RunOne() {
  std::function<void()> task;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    // One TBB task per submitted task, so the queue is never empty here; tasks leave it in
    // submission order whichever TBB task runs first.
    task = std::move(queue_.front());
    queue_.pop_front();
    ++running_;
  }
  task();
  task = nullptr;  // the captures are released before the task counts as finished
  std::lock_guard<std::mutex> lock(mutex_);
  --running_;
  if (--in_flight_ == 0) idle_.notify_all();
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

int WorkerPool::idle_threads() const {
  std::lock_guard<std::mutex> lock(mutex_);
  const std::size_t busy = std::min(in_flight_, static_cast<std::size_t>(num_threads_));
  return num_threads_ - static_cast<int>(busy);
}

}  // namespace geodesic::service
