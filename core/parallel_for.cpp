#include "core/parallel_for.h"

#include <algorithm>
#include <atomic>
#include <mutex>
#include <system_error>
#include <thread>
#include <vector>

namespace geodesic {

int ResolveThreadCount(int requested) {
  if (requested == 0) return std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  return std::max(1, requested);
}

absl::Status ParallelFor(std::size_t count, int threads,
                         const std::function<absl::Status(std::size_t)>& body) {
  const std::size_t workers =
      std::min(count, static_cast<std::size_t>(ResolveThreadCount(threads)));
  if (workers <= 1) {
    for (std::size_t i = 0; i < count; ++i) {
      if (absl::Status s = body(i); !s.ok()) return s;
    }
    return absl::OkStatus();
  }
  // Items are handed out one at a time: they are long and unequal (marches of different
  // reach), so a fixed split would leave threads idle.
  std::atomic<std::size_t> next{0};
  std::atomic<bool> failed{false};
  std::mutex mutex;
  std::size_t failed_item = count;  // guarded by mutex
  absl::Status failure;             // guarded by mutex
  auto work = [&] {
    while (!failed.load(std::memory_order_relaxed)) {
      const std::size_t i = next.fetch_add(1, std::memory_order_relaxed);
      if (i >= count) return;
      absl::Status s = body(i);
      if (s.ok()) continue;
      std::lock_guard<std::mutex> lock(mutex);
      if (i < failed_item) {
        failed_item = i;
        failure = std::move(s);
      }
      failed.store(true, std::memory_order_relaxed);
    }
  };
  std::vector<std::thread> helpers;
  helpers.reserve(workers - 1);
  for (std::size_t t = 1; t < workers; ++t) {
    try {
      helpers.emplace_back(work);
    } catch (const std::system_error&) {
      break;  // no more threads to be had: the ones started, and this one, do all the items
    }
  }
  work();
  for (std::thread& helper : helpers) helper.join();
  return failure;
}

absl::Status ParallelForSharing(
    std::size_t count, const ExecutionContext& execution,
    const std::function<absl::Status(std::size_t, const ExecutionContext&)>& body) {
  if (count == 0) return absl::OkStatus();
  const std::size_t threads = static_cast<std::size_t>(ResolveThreadCount(execution.threads));
  const std::size_t side_by_side = std::min(threads, count);
  const ExecutionContext per_item =
      execution.WithThreads(static_cast<int>(std::max<std::size_t>(1, threads / side_by_side)));
  return ParallelFor(count, static_cast<int>(side_by_side),
                     [&](std::size_t i) { return body(i, per_item); });
}

}  // namespace geodesic
