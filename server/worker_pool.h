// The compute pool: a TBB task arena of a fixed number of threads that gRPC handlers hand work
// to, so no gRPC thread ever runs a march.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>

#include <tbb/global_control.h>
#include <tbb/task_arena.h>

namespace geodesic::service {

class WorkerPool {
 public:
  // `num_threads` >= 1.
  explicit WorkerPool(int num_threads);
  // Waits for every submitted task to finish.
  ~WorkerPool();

  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  // Queues the task and returns at once (tbb::task_arena::enqueue). Tasks run in submission
  // order as threads free up; a task must not throw.
  void Submit(std::function<void()> task);

  // Blocks until no submitted task is queued or running.
  void WaitIdle();

  int num_threads() const { return num_threads_; }
  // Tasks submitted and not yet finished (queued or running).
  std::size_t in_flight() const;
  // Tasks currently running.
  std::size_t running() const;
  // Threads no submitted task is using or about to use: num_threads() minus the tasks queued or
  // running, at least 0.
  int idle_threads() const;

  // For the TBB task that carries a submission (worker_pool.cpp): runs the oldest queued task.
  void RunOne();

 private:
  const int num_threads_;
  // TBB's default worker count is the core count minus one; this lifts the limit so the arena
  // can really use num_threads workers. Process-wide: the smallest active limit wins.
  std::unique_ptr<tbb::global_control> parallelism_;
  tbb::task_arena arena_;
  mutable std::mutex mutex_;
  std::condition_variable idle_;
  std::size_t in_flight_ = 0;
  std::size_t running_ = 0;
  // Submitted tasks not yet started, oldest first.
  std::deque<std::function<void()>> queue_;
};

}  // namespace geodesic::service
