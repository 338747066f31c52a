// A cooperative cancellation hook for long computations.
#pragma once

#include <cstddef>
#include <functional>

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

}  // namespace geodesic
