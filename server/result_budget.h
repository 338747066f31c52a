// The bytes of computed results the server holds for calls still streaming them: a field
// computed for a client that reads it slowly, or not at all, stays in memory until it is
// written or the call ends (at the latest after --idle-timeout). Without a bound, a client that
// opens many calls and reads none of them makes the server hold a field per call.
#pragma once

#include <atomic>
#include <cstddef>

#include "absl/status/statusor.h"

namespace geodesic::service {

class ResultBudget {
 public:
  // What one result holds of the budget, returned when the Hold is destroyed or reset.
  class Hold {
   public:
    Hold() = default;
    Hold(Hold&& other) noexcept;
    Hold& operator=(Hold&& other) noexcept;
    ~Hold() { Release(); }

    std::size_t bytes() const { return bytes_; }

   private:
    friend class ResultBudget;
    Hold(ResultBudget* budget, std::size_t bytes) : budget_(budget), bytes_(bytes) {}
    void Release();

    ResultBudget* budget_ = nullptr;
    std::size_t bytes_ = 0;
  };

  // `limit_bytes` is --max-result-bytes.
  explicit ResultBudget(std::size_t limit_bytes) : limit_bytes_(limit_bytes) {}

  // Holds `bytes` for a result, or ResourceExhausted (naming the flag) when the results held
  // already leave less than that. Thread-safe.
  absl::StatusOr<Hold> TryHold(std::size_t bytes);

  std::size_t bytes_held() const { return held_.load(std::memory_order_relaxed); }
  std::size_t limit_bytes() const { return limit_bytes_; }

 private:
  const std::size_t limit_bytes_;
  std::atomic<std::size_t> held_{0};
};

}  // namespace geodesic::service
