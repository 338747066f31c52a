#include "server/result_budget.h"

#include <utility>

#include "absl/strings/str_cat.h"

namespace geodesic::service {

ResultBudget::Hold::Hold(Hold&& other) noexcept
    : budget_(std::exchange(other.budget_, nullptr)), bytes_(std::exchange(other.bytes_, 0)) {}

ResultBudget::Hold& ResultBudget::Hold::operator=(Hold&& other) noexcept {
  if (this != &other) {
    Release();
    budget_ = std::exchange(other.budget_, nullptr);
    bytes_ = std::exchange(other.bytes_, 0);
  }
  return *this;
}

void ResultBudget::Hold::Release() {
  if (budget_ != nullptr) budget_->held_.fetch_sub(bytes_, std::memory_order_relaxed);
  budget_ = nullptr;
  bytes_ = 0;
}

absl::StatusOr<ResultBudget::Hold> ResultBudget::TryHold(std::size_t bytes) {
  std::size_t held = held_.load(std::memory_order_relaxed);
  do {
    if (bytes > limit_bytes_ || held > limit_bytes_ - bytes) {
      return absl::ResourceExhaustedError(absl::StrCat(
          "the server holds ", held, " bytes of results for calls that have not read them yet; ",
          "this result's ", bytes, " bytes would pass the ", limit_bytes_,
          " of --max-result-bytes; retry later"));
    }
  } while (!held_.compare_exchange_weak(held, held + bytes, std::memory_order_relaxed));
  return Hold(this, bytes);
}

}  // namespace geodesic::service
