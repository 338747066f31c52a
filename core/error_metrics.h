// Accuracy metrics against a ground-truth field (docs/algorithm.md defines E_hole and E_exact).
#pragma once

#include <cstddef>
#include <span>

#include "core/triangle_mesh.h"

namespace geodesic {

struct RelativeError {
  double mean = 0;        // mean over compared vertices of |estimate - truth| / truth
  double mean_below = 0;  // the part of mean from the vertices whose estimate is below the truth
  double max = 0;
  std::size_t compared = 0;           // vertices with finite, positive truth and finite estimate
  std::size_t skipped_unreached = 0;  // finite truth but +inf estimate (counted, not averaged)
};

// Compares estimate[i] with truth[original_vertex[i]] (identity when original_vertex is empty).
// Vertices whose truth is 0 (sources) or not finite are skipped.
RelativeError MeanRelativeError(std::span<const double> estimate, std::span<const double> truth,
                                std::span<const VertexId> original_vertex = {});

}  // namespace geodesic
