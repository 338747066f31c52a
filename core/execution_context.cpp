#include "core/execution_context.h"

#include <string>

namespace geodesic {

absl::Status ExecutionContext::CheckNotCancelled(std::string_view what) const {
  if (cancelled()) return absl::CancelledError(std::string(what) + " cancelled");
  return absl::OkStatus();
}

}  // namespace geodesic
