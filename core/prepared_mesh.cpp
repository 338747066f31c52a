#include "core/prepared_mesh.h"

#include <optional>
#include <utility>

#include "absl/status/status.h"
#include "core/parallel_for.h"

#include "core/status_macros.h"

namespace geodesic {

struct PreparedMesh::Precomputed {
  MeshAnalysis analysis;
  MarchingStencils stencils;

  // The boundary analysis and the marching stencils, side by side: on a 1M-vertex mesh each
  // takes a few hundred milliseconds, and an upload waits for both.
  static Precomputed For(const TriangleMesh& mesh) {
    std::optional<MeshAnalysis> analysis;
    std::optional<MarchingStencils> stencils;
    const absl::Status built = ParallelFor(2, 0, [&](std::size_t part) {
      if (part == 0) {
        analysis = AnalyzeMesh(mesh);
      } else {
        stencils.emplace(mesh);
      }
      return absl::OkStatus();
    });
    (void)built;  // the parts cannot fail
    return {std::move(*analysis), std::move(*stencils)};
  }
};

// The mesh is read for the precomputations before the delegated constructor moves it in.
PreparedMesh::PreparedMesh(TriangleMesh mesh, const FilledDomainOptions& domain_options)
    : PreparedMesh(std::move(mesh), Precomputed::For(mesh), domain_options) {}

PreparedMesh::PreparedMesh(TriangleMesh&& mesh, Precomputed precomputed,
                           const FilledDomainOptions& domain_options)
    : mesh_(std::move(mesh)),
      analysis_(std::move(precomputed.analysis)),
      fmm_(mesh_, std::move(precomputed.stencils)),
      open_(fmm_, analysis_, domain_options) {}

std::shared_ptr<const PreparedMesh> PreparedMesh::Create(
    TriangleMesh mesh, const FilledDomainOptions& domain_options) {
  return std::shared_ptr<const PreparedMesh>(new PreparedMesh(std::move(mesh), domain_options));
}

absl::StatusOr<DistanceResult> PreparedMesh::Compute(const DistanceQuery& query) const {
  ASSIGN_OR_RETURN(DistanceAnswer answer,
                   AnswerDistanceQuery(*this, query.sources, query, query.execution));
  DistanceResult result;
  if (answer.uses_reference_values) {
    result.distance = answer.reference->distance;
    result.shadow = answer.reference->boundary_shadow;
  } else {
    result.distance = std::move(answer.open_boundary.distance);
    result.shadow = std::move(answer.open_boundary.shadow);
  }
  result.unreached_count = answer.unreached_count;
  result.shadow_count = answer.shadow_count;
  result.corrected_count = answer.corrected_count;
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
