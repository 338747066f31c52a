// A mesh with everything computed once for it: boundary analysis and solver precomputation.
// This is what the CLI and the server's cache hold; it is immutable and shared across threads.
#pragma once

#include <memory>
#include <span>

#include "absl/status/statusor.h"
#include "core/boundary_analysis.h"
#include "core/distance_query.h"
#include "core/fast_marching.h"
#include "core/open_boundary_fmm.h"
#include "core/triangle_mesh.h"

namespace geodesic {

// A query answered in one call: its options (method, lambda, max_distance; distance_query.h)
// and sources.
struct DistanceQuery : DistanceOptions {
  std::span<const SurfacePoint> sources;
  // Its threads build what an open-boundary query may be the first to need
  // (OpenBoundaryOptions::execution).
  ExecutionContext execution;
};

// The answer copied out of a DistanceAnswer: an open-boundary field's members. For FMM the
// distance is the reference's, the shadow its boundary shadow (empty on a mesh without
// boundary) and corrected_count is 0.
using DistanceResult = OpenBoundaryField;

class PreparedMesh {
 public:
  // `domain_options` shape the holes' fills that open-boundary queries march across
  // (PatchModel::kMarchedFill), built by the first query that needs them.
  static std::shared_ptr<const PreparedMesh> Create(TriangleMesh mesh,
                                                    const FilledDomainOptions& domain_options = {});

  const TriangleMesh& mesh() const { return mesh_; }
  const MeshAnalysis& analysis() const { return analysis_; }
  const FastMarchingSolver& fast_marching() const { return fmm_; }
  const OpenBoundarySolver& open_boundary() const { return open_; }

  // Runs the query (AnswerDistanceQuery) and copies the answer out. For FMM the shadow is the
  // reference field's boundary shadow (empty on a closed mesh).
  absl::StatusOr<DistanceResult> Compute(const DistanceQuery& query) const;

  std::size_t memory_bytes() const;

  PreparedMesh(const PreparedMesh&) = delete;
  PreparedMesh& operator=(const PreparedMesh&) = delete;

 private:
  // A mesh's precomputations that do not depend on each other, built side by side.
  struct Precomputed;
  PreparedMesh(TriangleMesh mesh, const FilledDomainOptions& domain_options);
  PreparedMesh(TriangleMesh&& mesh, Precomputed precomputed,
               const FilledDomainOptions& domain_options);
  TriangleMesh mesh_;
  MeshAnalysis analysis_;
  FastMarchingSolver fmm_;
  OpenBoundarySolver open_;
};

}  // namespace geodesic
