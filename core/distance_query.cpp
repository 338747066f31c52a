#include "core/distance_query.h"

#include <algorithm>
#include <cmath>
#include <utility>
#include <variant>

#include "absl/strings/str_format.h"
#include "core/prepared_mesh.h"
#include "core/status_macros.h"

namespace geodesic {

absl::Status DistanceOptions::Validate() const {
  RETURN_IF_ERROR(ValidateLambda(lambda));
  if (std::isnan(max_distance) || max_distance <= 0) {
    // Named as the request field is, since this is what a service client sees.
    return absl::InvalidArgumentError(
        absl::StrFormat("max_distance must be positive, got %g", max_distance));
  }
  return absl::OkStatus();
}

absl::Status CheckSourcesCanPropagate(const TriangleMesh& mesh,
                                      std::span<const SurfacePoint> sources) {
  for (const SurfacePoint& source : sources) {
    const VertexId* vertex = std::get_if<VertexId>(&source.location);
    // A face point, an out-of-range vertex (the solvers reject it with their own message) or a
    // vertex with faces: something can propagate, or the error is someone else's.
    if (vertex == nullptr || *vertex >= mesh.num_vertices() ||
        !mesh.vertex_corners(*vertex).empty()) {
      return absl::OkStatus();
    }
  }
  if (sources.empty()) return absl::OkStatus();
  const VertexId first = std::get<VertexId>(sources.front().location);
  return absl::FailedPreconditionError(absl::StrFormat(
      "every source is an isolated vertex of this mesh (e.g. vertex %d, which no face uses): "
      "no distance can propagate from them",
      first));
}

absl::StatusOr<DistanceField> ComputeReferenceField(const PreparedMesh& mesh,
                                                    std::span<const SurfacePoint> sources,
                                                    double max_distance,
                                                    const ExecutionContext& execution) {
  FastMarchingOptions options;
  options.max_distance = max_distance;
  options.execution = execution;
  return mesh.fast_marching().Compute(sources, options);
}

std::span<const double> DistanceAnswer::distance() const {
  if (uses_reference_values) return reference->distance;
  return open_boundary.distance;
}

std::span<const std::uint8_t> DistanceAnswer::shadow() const {
  if (!uses_reference_values) return open_boundary.shadow;
  if (!reference->boundary_shadow.empty()) return reference->boundary_shadow;
  return zero_shadow_;
}

absl::StatusOr<DistanceAnswer> AnswerFromReference(const PreparedMesh& mesh,
                                                   std::span<const SurfacePoint> sources,
                                                   const DistanceOptions& options,
                                                   std::shared_ptr<const DistanceField> reference,
                                                   const ExecutionContext& execution) {
  DistanceAnswer answer;
  answer.reference = std::move(reference);
  if (options.method == DistanceMethod::kFastMarching) {
    answer.uses_reference_values = true;
    answer.unreached_count = answer.reference->unreached_count;
    const std::vector<std::uint8_t>& boundary_shadow = answer.reference->boundary_shadow;
    answer.shadow_count = static_cast<std::size_t>(
        std::count(boundary_shadow.begin(), boundary_shadow.end(), std::uint8_t{1}));
    if (boundary_shadow.empty()) answer.zero_shadow_.assign(answer.reference->distance.size(), 0);
    return answer;
  }
  OpenBoundaryOptions open_options;
  open_options.lambda = options.lambda;
  open_options.max_distance = options.max_distance;
  open_options.execution = execution;
  ASSIGN_OR_RETURN(answer.open_boundary,
                   mesh.open_boundary().Compute(sources, *answer.reference, open_options));
  answer.unreached_count = answer.open_boundary.unreached_count;
  answer.shadow_count = answer.open_boundary.shadow_count;
  answer.corrected_count = answer.open_boundary.corrected_count;
  return answer;
}

absl::StatusOr<DistanceAnswer> AnswerDistanceQuery(const PreparedMesh& mesh,
                                                   std::span<const SurfacePoint> sources,
                                                   const DistanceOptions& options,
                                                   const ExecutionContext& execution) {
  RETURN_IF_ERROR(options.Validate());
  ASSIGN_OR_RETURN(DistanceField reference,
                   ComputeReferenceField(mesh, sources, options.max_distance, execution));
  return AnswerFromReference(mesh, sources, options,
                             std::make_shared<const DistanceField>(std::move(reference)),
                             execution);
}

}  // namespace geodesic
