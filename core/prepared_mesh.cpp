#include "core/prepared_mesh.h"

#include <utility>

namespace geodesic {

PreparedMesh::PreparedMesh(TriangleMesh mesh, const FilledDomainOptions& domain_options)
    : mesh_(std::move(mesh)),
      analysis_(AnalyzeMesh(mesh_)),
      fmm_(mesh_),
      open_(fmm_, analysis_, domain_options) {}

std::shared_ptr<const PreparedMesh> PreparedMesh::Create(
    TriangleMesh mesh, const FilledDomainOptions& domain_options) {
  return std::shared_ptr<const PreparedMesh>(new PreparedMesh(std::move(mesh), domain_options));
}

absl::StatusOr<DistanceResult> PreparedMesh::Compute(const DistanceQuery& query,
                                                     const DistanceField* reference) const {
  DistanceResult result;
  FastMarchingOptions fmm_options;
  fmm_options.max_distance = query.max_distance;
  fmm_options.cancel = query.cancel;
  if (query.method == DistanceMethod::kFastMarching) {
    absl::StatusOr<DistanceField> field = fmm_.Compute(query.sources, fmm_options);
    if (!field.ok()) return field.status();
    result.distance = std::move(field->distance);
    result.shadow = std::move(field->boundary_shadow);
    result.unreached_count = field->unreached_count;
    return result;
  }
  OpenBoundaryOptions options;
  options.lambda = query.lambda;
  options.max_distance = query.max_distance;
  options.cancel = query.cancel;
  options.table_threads = query.table_threads;
  absl::StatusOr<OpenBoundaryField> field = reference != nullptr
                                                ? open_.Compute(query.sources, *reference, options)
                                                : open_.Compute(query.sources, options);
  if (!field.ok()) return field.status();
  result.distance = std::move(field->distance);
  result.shadow = std::move(field->shadow);
  result.unreached_count = field->unreached_count;
  result.shadow_count = field->shadow_count;
  result.corrected_count = field->corrected_count;
  return result;
}

std::size_t PreparedMesh::memory_bytes() const {
  std::size_t analysis_bytes =
      sizeof(analysis_) + analysis_.boundary_loop_of_vertex.capacity() * sizeof(int);
  for (const BoundaryLoop& loop : analysis_.boundary_loops) {
    analysis_bytes += sizeof(loop) + loop.vertices.capacity() * sizeof(VertexId);
  }
  return sizeof(*this) + mesh_.memory_bytes() + analysis_bytes + fmm_.memory_bytes() +
         open_.memory_bytes();
}

}  // namespace geodesic
