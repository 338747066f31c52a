// Independent work items on a few std::threads, for the one-off precomputations of a mesh (the
// crossing tables): every item writes its own slot, so the result does not depend on the
// thread count or on which thread ran what.
//
// Plain std::threads rather than a TBB arena: the items are few and long (whole marches), the
// threads are started and joined inside the call, and ThreadSanitizer sees both, so the core's
// concurrency stays checkable without annotations. Internal to core.
#pragma once

#include <cstddef>
#include <functional>

#include "absl/status/status.h"
#include "core/execution_context.h"

namespace geodesic {

// 0 means one thread per hardware thread; anything below 1 otherwise means 1.
int ResolveThreadCount(int requested);

// Calls body(i) once for every i in [0, count), on up to `threads` threads (the calling thread
// is one of them; ResolveThreadCount applies). Once an item fails, items not started yet are
// skipped. Returns OK, or the error of the lowest-numbered item that failed.
absl::Status ParallelFor(std::size_t count, int threads,
                         const std::function<absl::Status(std::size_t)>& body);

// ParallelFor over `count` items within `execution`'s thread budget: one item per thread while
// there are more items than threads; the threads left over share each item's own work, through
// the context body(i, context) is given (its threads: the budget over the items side by side).
absl::Status ParallelForSharing(
    std::size_t count, const ExecutionContext& execution,
    const std::function<absl::Status(std::size_t, const ExecutionContext&)>& body);

}  // namespace geodesic
