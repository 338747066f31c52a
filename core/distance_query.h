// A distance query, the one way it is answered: the plain FMM reference first, then, for
// open-boundary, the correction of its shadow; plain FMM answers straight from the reference.
// The CLI, the service (which keeps references in a cache between the two steps) and the tests
// all answer through these functions, so local and remote results are the same bit for bit.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/execution_context.h"
#include "core/fast_marching.h"
#include "core/open_boundary_fmm.h"
#include "core/surface_point.h"
#include "core/triangle_mesh.h"

namespace geodesic {

class PreparedMesh;

enum class DistanceMethod { kFastMarching, kOpenBoundary };

// The parameters of a query, with their defaults; every layer that carries a query (CLI flags,
// client requests, service requests) holds or extends this struct rather than copying fields.
struct DistanceOptions {
  DistanceMethod method = DistanceMethod::kOpenBoundary;
  // Open-boundary: weight of the reference field in the queue priority, in [0, 1]. Ignored by
  // FMM, but validated for both, so a bad request fails the same way whatever the method.
  double lambda = OpenBoundaryOptions{}.lambda;
  // Vertices farther than this are +inf (unreached). Positive; +inf for no limit.
  double max_distance = kInfinity;

  // InvalidArgument for lambda outside [0, 1] or NaN, or max_distance NaN or not positive.
  absl::Status Validate() const;
};

// FailedPrecondition when every source is an isolated vertex (one no face uses): on this mesh
// such a query cannot reach anything, which is a property of the mesh rather than a malformed
// request. Sources the solvers would reject are left for them to report.
absl::Status CheckSourcesCanPropagate(const TriangleMesh& mesh,
                                      std::span<const SurfacePoint> sources);

// Step 1: the plain FMM reference for the sources and max_distance. It is FMM's answer and the
// input of the open-boundary correction, and does not depend on method or lambda, so callers
// may keep it for other queries with the same sources and max_distance.
absl::StatusOr<DistanceField> ComputeReferenceField(const PreparedMesh& mesh,
                                                    std::span<const SurfacePoint> sources,
                                                    double max_distance,
                                                    const ExecutionContext& execution = {});

// The answer to a query. FMM answers straight from the (possibly shared) reference field;
// open-boundary owns its result.
struct DistanceAnswer {
  std::span<const double> distance() const;
  // One 0/1 per vertex: for open-boundary the re-marched shadow region, for FMM the reference
  // field's boundary shadow (all zeros on a closed mesh).
  std::span<const std::uint8_t> shadow() const;

  std::size_t unreached_count = 0;
  std::size_t shadow_count = 0;
  std::size_t corrected_count = 0;

  std::shared_ptr<const DistanceField> reference;
  OpenBoundaryField open_boundary;  // empty for FMM
  bool uses_reference_values = false;

 private:
  friend absl::StatusOr<DistanceAnswer> AnswerFromReference(const PreparedMesh&,
                                                            std::span<const SurfacePoint>,
                                                            const DistanceOptions&,
                                                            std::shared_ptr<const DistanceField>,
                                                            const ExecutionContext&);
  std::vector<std::uint8_t> zero_shadow_;  // FMM on a closed mesh
};

// Step 2: answers from `reference` (ComputeReferenceField for the same sources and
// options.max_distance). `execution`'s threads build what an open-boundary query may be the
// first to need (OpenBoundaryOptions::execution).
absl::StatusOr<DistanceAnswer> AnswerFromReference(const PreparedMesh& mesh,
                                                   std::span<const SurfacePoint> sources,
                                                   const DistanceOptions& options,
                                                   std::shared_ptr<const DistanceField> reference,
                                                   const ExecutionContext& execution = {});

// Both steps: validation, the reference, the answer.
absl::StatusOr<DistanceAnswer> AnswerDistanceQuery(const PreparedMesh& mesh,
                                                   std::span<const SurfacePoint> sources,
                                                   const DistanceOptions& options,
                                                   const ExecutionContext& execution = {});

}  // namespace geodesic
