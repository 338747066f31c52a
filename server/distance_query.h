// One distance request run against a cached mesh, with the reference field taken from (or put
// into) the reference cache. Transport-free: the gRPC handlers parse, call this on a worker,
// and stream the outcome.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "absl/status/statusor.h"
#include "core/cancellation.h"
#include "core/prepared_mesh.h"
#include "core/surface_point.h"
#include "server/mesh_cache.h"
#include "server/reference_cache.h"

namespace geodesic::service {

struct DistanceParams {
  std::vector<SurfacePoint> sources;
  DistanceMethod method = DistanceMethod::kOpenBoundary;
  double lambda = 0.5;
  double max_distance = kInfinity;
  bool return_shadow = false;
};

// InvalidArgument for lambda outside [0, 1] or NaN (for either method, so a bad request fails
// the same way whatever the method) and for max_distance that is NaN or not positive; the
// remaining checks (sources on the mesh) are the core's.
absl::Status ValidateDistanceParams(const DistanceParams& params);

// FailedPrecondition when every source is an isolated vertex (one no face uses): on this mesh
// such a query cannot reach anything, which is a property of the stored mesh rather than a
// malformed request. Sources the core would reject are left for the core to report.
absl::Status CheckSourcesCanPropagate(const TriangleMesh& mesh,
                                      std::span<const SurfacePoint> sources);

struct DistanceOutcome {
  // Exactly the values PreparedMesh::Compute returns for the same query.
  std::span<const double> distance() const;
  // When requested, one 0/1 per vertex: for open-boundary the re-marched shadow region, for FMM
  // the reference field's boundary shadow (all zeros on a closed mesh), as the local CLI
  // reports them. Empty when not requested.
  std::span<const std::uint8_t> shadow() const;

  std::size_t unreached_count = 0;
  std::size_t shadow_count = 0;
  std::size_t corrected_count = 0;
  bool reference_cache_hit = false;
  double compute_ms = 0;

  // FMM answers straight from the (possibly shared) reference field; open-boundary owns its
  // result.
  std::shared_ptr<const DistanceField> reference;
  DistanceResult open_boundary;
  std::vector<std::uint8_t> zero_shadow;  // FMM on a closed mesh, when the mask is requested
  bool uses_reference_values = false;
  bool keep_shadow = false;
};

// Runs the query. `cancel` is polled by the marches (see core/cancellation.h). A reference field
// it computes goes into `reference_cache` only while `mesh_cache` still holds the mesh, so a
// query that outlives a DeleteMesh or an eviction leaves no field of the gone mesh behind.
// `table_threads` is how many threads build the crossing tables the query may be the first to
// need (the server passes 1 plus its workers idle at the time).
absl::StatusOr<DistanceOutcome> RunDistanceQuery(const CachedMesh& mesh,
                                                 const MeshCache& mesh_cache,
                                                 ReferenceFieldCache& reference_cache,
                                                 const DistanceParams& params,
                                                 const CancelCallback& cancel, int table_threads);

}  // namespace geodesic::service
