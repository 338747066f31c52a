// What a computation may spend and when it must stop: one value passed unchanged from whoever
// starts the work (a service call, the CLI, a test) to every solver it runs, so no options
// struct repeats its own cancel hook or thread count.
#pragma once

#include <cstddef>
#include <functional>
#include <string_view>

#include "absl/status/status.h"

namespace geodesic {

// Called periodically (every kCancelPollInterval steps of a march); returning true stops the
// computation, which then returns absl::CancelledError. It must be cheap and thread-safe with
// respect to whoever flips it (e.g. read an atomic or a gRPC context's IsCancelled()), and may
// be called from several threads at once (the marches of a table build run side by side).
using CancelCallback = std::function<bool()>;

// Steps between two polls: vertex acceptances, queue pops of the open-boundary re-march, or
// vertices visited while it seeds the shadow. A step costs up to a few microseconds (a re-march
// pop across a hole offers to the whole rim), so a stop is noticed within a few milliseconds;
// the poll itself (an atomic load and a clock read) is noise at this interval. A power of two.
inline constexpr std::size_t kCancelPollInterval = 1024;

struct ExecutionContext {
  // Empty: never cancelled.
  CancelCallback cancel;
  // Threads for the parallel parts of a computation: a mesh's one-off precomputations (the
  // crossing tables, the fills' calibration), side by side (parallel_for.h: 0 = one per
  // hardware thread), and an open-boundary query's reference beside its march over the filled
  // domain. Marches themselves are single-threaded, and no result depends on it.
  int threads = 0;

  bool cancelled() const { return cancel && cancel(); }
  // Cancelled("<what> cancelled") once `cancel` fired, OK before.
  absl::Status CheckNotCancelled(std::string_view what) const;
  // The same cancel hook with another thread budget, for a part of the work that shares the
  // budget with others running beside it.
  ExecutionContext WithThreads(int part_threads) const { return {cancel, part_threads}; }
};

}  // namespace geodesic
