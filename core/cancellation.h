// A cooperative cancellation hook for long computations.
#pragma once

#include <functional>

namespace geodesic {

// Called periodically (every few thousand vertex acceptances); returning true stops the
// computation, which then returns absl::CancelledError. It must be cheap and thread-safe with
// respect to whoever flips it (e.g. read an atomic or a gRPC context's IsCancelled()).
using CancelCallback = std::function<bool()>;

}  // namespace geodesic
