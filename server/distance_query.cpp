#include "server/distance_query.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <utility>
#include <variant>

#include "absl/strings/str_format.h"

namespace geodesic::service {

absl::Status ValidateDistanceParams(const DistanceParams& params) {
  if (std::isnan(params.lambda) || params.lambda < 0 || params.lambda > 1) {
    // Worded as the core words it, so a local and a remote run fail with the same message.
    return absl::InvalidArgumentError(
        absl::StrFormat("lambda must lie in [0, 1], got %g", params.lambda));
  }
  if (std::isnan(params.max_distance) || params.max_distance <= 0) {
    return absl::InvalidArgumentError(
        absl::StrFormat("max_distance must be positive, got %g", params.max_distance));
  }
  if (params.sources.empty()) {
    return absl::InvalidArgumentError("no sources given");
  }
  return absl::OkStatus();
}

absl::Status CheckSourcesCanPropagate(const TriangleMesh& mesh,
                                      std::span<const SurfacePoint> sources) {
  for (const SurfacePoint& source : sources) {
    const VertexId* vertex = std::get_if<VertexId>(&source.location);
    // A face point, an out-of-range vertex (the core rejects it with its own message) or a
    // vertex with faces: something can propagate, or the error is someone else's.
    if (vertex == nullptr || *vertex >= mesh.num_vertices() ||
        !mesh.vertex_corners(*vertex).empty()) {
      return absl::OkStatus();
    }
  }
  const VertexId first = std::get<VertexId>(sources.front().location);
  return absl::FailedPreconditionError(absl::StrFormat(
      "every source is an isolated vertex of this mesh (e.g. vertex %d, which no face uses): "
      "no distance can propagate from them",
      first));
}

std::span<const double> DistanceOutcome::distance() const {
  if (uses_reference_values) return reference->distance;
  return open_boundary.distance;
}

std::span<const std::uint8_t> DistanceOutcome::shadow() const {
  if (!keep_shadow) return {};
  if (!uses_reference_values) return open_boundary.shadow;
  if (!reference->boundary_shadow.empty()) return reference->boundary_shadow;
  return zero_shadow;
}

absl::StatusOr<DistanceOutcome> RunDistanceQuery(const CachedMesh& mesh,
                                                 const MeshCache& mesh_cache,
                                                 ReferenceFieldCache& reference_cache,
                                                 const DistanceParams& params,
                                                 const CancelCallback& cancel, int table_threads) {
  if (absl::Status status = ValidateDistanceParams(params); !status.ok()) return status;
  const auto start = std::chrono::steady_clock::now();
  const PreparedMesh& prepared = *mesh.mesh;
  if (absl::Status status = CheckSourcesCanPropagate(prepared.mesh(), params.sources);
      !status.ok()) {
    return status;
  }

  DistanceOutcome outcome;
  const ReferenceKey key = MakeReferenceKey(mesh.id, params.sources, params.max_distance);
  outcome.reference = reference_cache.Find(key);
  outcome.reference_cache_hit = outcome.reference != nullptr;
  if (!outcome.reference_cache_hit) {
    // The same call PreparedMesh::Compute makes for plain FMM, so the cached field is the FMM
    // answer bit for bit and a valid reference for the open-boundary solver.
    FastMarchingOptions options;
    options.max_distance = params.max_distance;
    options.cancel = cancel;
    absl::StatusOr<DistanceField> field = prepared.fast_marching().Compute(params.sources, options);
    if (!field.ok()) return field.status();
    outcome.reference = std::make_shared<const DistanceField>(*std::move(field));
    reference_cache.Insert(key, outcome.reference);
    // DeleteMesh (and eviction) erase the mesh, then its fields. Checking after the insert
    // covers every interleaving: either the erase of the fields comes later and removes this
    // one, or the mesh is already gone here and this query removes it.
    if (!mesh_cache.Contains(mesh.id)) reference_cache.EraseMesh(mesh.id);
  }

  if (params.method == DistanceMethod::kFastMarching) {
    outcome.uses_reference_values = true;
    outcome.unreached_count = outcome.reference->unreached_count;
    const std::vector<std::uint8_t>& boundary_shadow = outcome.reference->boundary_shadow;
    outcome.shadow_count = static_cast<std::size_t>(
        std::count(boundary_shadow.begin(), boundary_shadow.end(), std::uint8_t{1}));
    outcome.keep_shadow = params.return_shadow;
    if (params.return_shadow && boundary_shadow.empty()) {
      outcome.zero_shadow.assign(outcome.reference->distance.size(), 0);
    }
  } else {
    DistanceQuery query;
    query.sources = params.sources;
    query.method = DistanceMethod::kOpenBoundary;
    query.lambda = params.lambda;
    query.max_distance = params.max_distance;
    query.cancel = cancel;
    query.table_threads = table_threads;
    absl::StatusOr<DistanceResult> result = prepared.Compute(query, outcome.reference.get());
    if (!result.ok()) return result.status();
    outcome.open_boundary = *std::move(result);
    outcome.unreached_count = outcome.open_boundary.unreached_count;
    outcome.shadow_count = outcome.open_boundary.shadow_count;
    outcome.corrected_count = outcome.open_boundary.corrected_count;
    outcome.keep_shadow = params.return_shadow;
  }
  outcome.compute_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return outcome;
}

}  // namespace geodesic::service
