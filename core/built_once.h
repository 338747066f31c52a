// A value built once, on first need, by whichever caller needs it first, and then shared: the
// per-mesh precomputations that queries trigger (a hole's crossing table, the filled domain).
// Concurrent callers wait for the one build; waiting and building are cancellable, and a build
// that fails or is cancelled leaves nothing, so the next caller builds it again. Internal to core.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/execution_context.h"

namespace geodesic {

template <typename T>
class BuiltOnce {
 public:
  // The value, or nullptr until it is built. Once non-null it never changes.
  const T* get() const { return ready_.load(std::memory_order_acquire); }

  // The value, built with `build` (returning absl::StatusOr<std::unique_ptr<const T>>) unless
  // it is built already or another caller is building it, whose build this call then waits for
  // (polling `execution`'s cancel hook every few milliseconds: that build may take a while).
  // Cancelled when it fired while waiting; `build`'s error when it failed.
  template <typename Build>
  absl::StatusOr<const T*> GetOrBuild(const ExecutionContext& execution, Build&& build) const {
    if (const T* built = get()) return built;
    std::unique_lock lock(mutex_);
    while (building_) {
      if (execution.cancelled()) return absl::CancelledError("distance computation cancelled");
      build_ended_.wait_for(lock, std::chrono::milliseconds(kCancelWaitMs));
    }
    if (const T* built = ready_.load(std::memory_order_relaxed)) return built;
    building_ = true;
    lock.unlock();
    absl::StatusOr<std::unique_ptr<const T>> value = build();
    lock.lock();
    building_ = false;
    if (value.ok()) {
      value_ = *std::move(value);
      ready_.store(value_.get(), std::memory_order_release);
    }
    lock.unlock();
    build_ended_.notify_all();
    if (!value.ok()) return value.status();
    return get();
  }

 private:
  // How often a caller waiting for another's build checks its own cancellation.
  static constexpr int kCancelWaitMs = 5;

  mutable std::mutex mutex_;
  mutable std::condition_variable build_ended_;
  mutable bool building_ = false;           // guarded by mutex_
  mutable std::unique_ptr<const T> value_;  // written once, before ready_ is set
  mutable std::atomic<const T*> ready_{nullptr};
};

}  // namespace geodesic
