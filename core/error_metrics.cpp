#include "core/error_metrics.h"

#include <algorithm>
#include <cmath>

namespace geodesic {

RelativeError MeanRelativeError(std::span<const double> estimate, std::span<const double> truth,
                                std::span<const VertexId> original_vertex) {
  RelativeError result;
  double sum = 0, sum_below = 0;
  for (std::size_t i = 0; i < estimate.size(); ++i) {
    const std::size_t j = original_vertex.empty() ? i : original_vertex[i];
    if (j >= truth.size()) continue;  // no ground truth for this vertex
    const double t = truth[j];
    // Sources (distance 0) have no relative error, and unreached truth has nothing to compare.
    if (!std::isfinite(t) || !(t > 0)) continue;
    const double e = estimate[i];
    if (!std::isfinite(e)) {
      ++result.skipped_unreached;
      continue;
    }
    const double relative = std::abs(e - t) / t;
    sum += relative;
    if (e < t) sum_below += relative;
    result.max = std::max(result.max, relative);
    ++result.compared;
  }
  if (result.compared > 0) {
    result.mean = sum / static_cast<double>(result.compared);
    result.mean_below = sum_below / static_cast<double>(result.compared);
  }
  return result;
}

}  // namespace geodesic
