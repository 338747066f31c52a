// Fast marching for geodesic distance on triangle meshes (plain FMM, the reference field).
//
// Solves |grad d| = 1 from one or more sources with a Dijkstra-like sweep. Two triangle updates:
//  - kVirtualSource (default): unfold the point S with |SA| = d(A), |SB| = d(B) across edge AB and
//    take d(C) = |SC| when the segment S->C crosses AB. Exact for a single point source on a
//    developable strip; measured about 4x more accurate than the planar update on real meshes.
//  - kPlanar: the textbook linear update (Kimmel-Sethian), kept for comparison.
// Both fall back to the point-source updates d(A) + |AC|, d(B) + |BC| when causality fails.
// Obtuse corners are split by unfolding the neighbouring triangles until a vertex in the corner's
// acute section is found (Kimmel-Sethian), so the update cone at every corner is acute.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "absl/status/statusor.h"
#include "core/execution_context.h"
#include "core/marching_stencils.h"
#include "core/surface_point.h"
#include "core/triangle_mesh.h"

namespace geodesic {

inline constexpr double kInfinity = std::numeric_limits<double>::infinity();

struct FastMarchingOptions {
  UpdateRule update_rule = UpdateRule::kVirtualSource;
  // Replace obtuse corners by the unfolded acute stencils. Off only to measure what the
  // unfolding buys (docs/benchmarks.md).
  bool unfold_obtuse_corners = true;
  // Vertices farther than this are not computed and report +inf. Must be > 0 (NaN rejected).
  double max_distance = kInfinity;
  // When not empty, the march stops as soon as every one of these vertices is accepted. Their
  // values, and those of every vertex accepted before them, are what a full run gives (a value
  // is final once accepted); the vertices not reached by then report +inf, as beyond
  // max_distance. For distances to a few vertices (point to point), where a full run would
  // march the whole mesh. Every entry must be a vertex of the mesh.
  std::span<const VertexId> stop_when_accepted;
  // When not empty, one entry per vertex: only the vertices whose entry is non-zero are marched
  // (the others, and what only they would reach, report +inf), for a march confined to the
  // region a result can come from (a path's retrace, geodesic_path.h). The sources' own values
  // are placed whatever their entries.
  std::span<const std::uint8_t> confine_to;
  // Its cancel hook is polled every kCancelPollInterval accepted vertices; the march is
  // single-threaded (execution_context.h).
  ExecutionContext execution;
};

struct DistanceField {
  // Per vertex, in mesh units. +inf where no path exists (another component, an isolated vertex)
  // or beyond max_distance. Never NaN, never negative; with up to 8 sources, never below the
  // straight-line distance to the nearest source.
  std::vector<double> distance;
  std::size_t unreached_count = 0;  // number of +inf entries
  // Per vertex, 1 where the value came, directly or through its update chain, from a
  // point-source update pivoting at a boundary vertex: the region the holes cast a shadow on.
  // Empty when the mesh has no boundary.
  std::vector<std::uint8_t> boundary_shadow;

  // Bytes the field holds (what a cache of fields counts).
  std::size_t memory_bytes() const {
    return sizeof(DistanceField) + distance.capacity() * sizeof(double) +
           boundary_shadow.capacity() * sizeof(std::uint8_t);
  }
};

// Precomputes the marching stencils (including obtuse-corner unfoldings) once per mesh; Compute
// is const and thread-safe, with all scratch memory local to the call.
class FastMarchingSolver {
 public:
  // `mesh` must outlive the solver.
  explicit FastMarchingSolver(const TriangleMesh& mesh);
  // The same with the stencils built already (MarchingStencils(mesh)), for a caller that builds
  // them beside its other precomputations.
  FastMarchingSolver(const TriangleMesh& mesh, MarchingStencils stencils);

  // InvalidArgument for no sources, a source not on the mesh, a bad max_distance, a
  // stop_when_accepted entry that is not a vertex or a confine_to of the wrong size; Cancelled when
  // options.execution.cancel fired.
  absl::StatusOr<DistanceField> Compute(std::span<const SurfacePoint> sources,
                                        const FastMarchingOptions& options = {}) const;

  const TriangleMesh& mesh() const { return mesh_; }
  const MarchingStencils& stencils() const { return stencils_; }
  std::size_t memory_bytes() const { return stencils_.memory_bytes(); }

 private:
  const TriangleMesh& mesh_;
  MarchingStencils stencils_;
};

// InvalidArgument when `sources` is empty or a source is not on the mesh (the message names it).
absl::Status ValidateSources(const TriangleMesh& mesh, std::span<const SurfacePoint> sources);
// InvalidArgument unless max_distance > 0 (+inf allowed, NaN rejected).
absl::Status ValidateMaxDistance(double max_distance);

// One-shot convenience: builds a solver and runs it.
absl::StatusOr<DistanceField> ComputeFastMarching(const TriangleMesh& mesh,
                                                  std::span<const SurfacePoint> sources,
                                                  const FastMarchingOptions& options = {});

}  // namespace geodesic
