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

}  // namespace geodesic
