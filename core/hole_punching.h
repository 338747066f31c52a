// Punching holes into a closed mesh: the input of every accuracy experiment.
//
// Removes geodesic balls (plain FMM distance from a random centre vertex below a radius) and keeps
// the largest edge- and vertex-manifold component, with a map back to the original vertices so
// fields on the holed mesh can be compared with fields on the original.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "absl/status/statusor.h"
#include "core/triangle_mesh.h"

namespace geodesic {

struct HolePunchOptions {
  int num_holes = 3;
  // Geodesic radius of each hole as a fraction of sqrt(total surface area); in (0, 0.5].
  double radius_fraction = 0.08;
  std::uint64_t seed = 1;
  // When set, no hole may touch this vertex (its distance to every hole centre exceeds the
  // radius by at least one mean edge length), and it must survive in the kept component.
  std::optional<VertexId> keep_vertex;
};

struct PunchedMesh {
  TriangleMesh mesh;
  // For each vertex of `mesh`, its index in the original mesh.
  std::vector<VertexId> original_vertex;
  // The hole centres, as original vertex indices.
  std::vector<VertexId> hole_centers;
  // New index of options.keep_vertex, when one was given.
  std::optional<VertexId> kept_vertex;
};

// InvalidArgument for bad options (num_holes < 1, radius out of range, keep_vertex out of range);
// FailedPrecondition when no placement keeping the vertex was found within a bounded number of
// attempts (deterministic for a given seed).
absl::StatusOr<PunchedMesh> PunchHoles(const TriangleMesh& mesh, const HolePunchOptions& options);

}  // namespace geodesic
