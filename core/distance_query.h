// A distance query, the one way it is answered: the plain FMM reference first, then, for
// open-boundary, the correction of its shadow; plain FMM answers straight from the reference.
// The CLI, the service (which keeps references in a cache between the two steps) and the tests
// all answer through these functions, so local and remote results are the same bit for bit.
//
// A query may ask for the values at some surface points (targets) only. Its march then stops
// once every target's value is final, where that is exact (TargetStopVertices), and the answer
// is restricted to the targets (RestrictToTargets); the values are those of the full field.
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
  // Open-boundary: weight of the reference field in the queue priority of the paper's shadow
  // re-march, in [0, 1] (OpenBoundaryOptions::lambda; the default model does not read it).
  // Ignored by FMM, but validated for both, so a bad request fails the same way whatever the
  // method.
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

// The value of a per-vertex field at a surface point: a vertex's own value; inside a face, the
// barycentric blend of its corners' values over the corners of nonzero weight (+inf when one of
// them is +inf). `point` must lie on the mesh (ValidateSurfacePoint).
double ValueAt(const TriangleMesh& mesh, std::span<const double> field, const SurfacePoint& point);

// InvalidArgument naming the target by its index when it does not lie on the mesh.
absl::Status ValidateTargets(const TriangleMesh& mesh, std::span<const SurfacePoint> targets);

// The vertices whose acceptance makes every target's value final, so that the reference march
// may stop there: the vertex targets and the corners of the face-point targets. Empty (march the
// whole mesh) when stopping is not exact for `method` on this mesh: open-boundary on a mesh with
// boundary re-marches the whole mesh across the holes' fills and clamps it to the reference,
// so any vertex may still drop below its reference value, and it needs the reference
// everywhere. Plain FMM stops (a value is final once accepted), and so does open-boundary on a
// closed mesh, whose answer is the reference itself.
std::vector<VertexId> TargetStopVertices(const PreparedMesh& mesh, DistanceMethod method,
                                         std::span<const SurfacePoint> targets);

// Step 1: the plain FMM reference for the sources and max_distance. It is FMM's answer and the
// input of the open-boundary correction, and does not depend on method or lambda, so callers
// may keep it for other queries with the same sources and max_distance. With
// `stop_when_accepted` (TargetStopVertices) the march stops once those vertices are accepted:
// the field is then final only at the vertices accepted by then (+inf beyond), enough for the
// targets and for nothing else, so it must not be kept for other queries.
absl::StatusOr<DistanceField> ComputeReferenceField(
    const PreparedMesh& mesh, std::span<const SurfacePoint> sources, double max_distance,
    const ExecutionContext& execution = {}, std::span<const VertexId> stop_when_accepted = {});

// The answer to a query. FMM answers straight from the (possibly shared) reference field;
// open-boundary owns its result.
// After RestrictToTargets every per-vertex quantity is per target instead, in target order.
struct DistanceAnswer {
  std::span<const double> distance() const;
  // One 0/1 per vertex: for open-boundary the re-marched shadow region, for FMM the reference
  // field's boundary shadow (all zeros on a closed mesh). At a face-point target, 1 when a
  // corner of nonzero weight has it.
  std::span<const std::uint8_t> shadow() const;

  std::size_t unreached_count = 0;
  std::size_t shadow_count = 0;
  // Vertices (targets) whose value dropped below the reference's.
  std::size_t corrected_count = 0;

  std::shared_ptr<const DistanceField> reference;
  OpenBoundaryField open_boundary;  // empty for FMM
  bool uses_reference_values = false;

  // Bytes the answer keeps alive: its own arrays and the reference field it shares (which a
  // cache may hold as well, or may have dropped since).
  std::size_t memory_bytes() const;

 private:
  friend absl::StatusOr<DistanceAnswer> AnswerFromReference(const PreparedMesh&,
                                                            std::span<const SurfacePoint>,
                                                            const DistanceOptions&,
                                                            std::shared_ptr<const DistanceField>,
                                                            const ExecutionContext&);
  friend absl::Status RestrictToTargets(const TriangleMesh&, std::span<const SurfacePoint>,
                                        DistanceAnswer&);
  std::vector<std::uint8_t> zero_shadow_;  // FMM on a closed mesh
  // RestrictToTargets: the values and shadow bits at the targets, which distance() and
  // shadow() then return.
  bool at_targets_ = false;
  std::vector<double> target_distance_;
  std::vector<std::uint8_t> target_shadow_;
};

// Step 2: answers from `reference` (ComputeReferenceField for the same sources and
// options.max_distance). `execution`'s threads build what an open-boundary query may be the
// first to need (OpenBoundaryOptions::execution).
absl::StatusOr<DistanceAnswer> AnswerFromReference(const PreparedMesh& mesh,
                                                   std::span<const SurfacePoint> sources,
                                                   const DistanceOptions& options,
                                                   std::shared_ptr<const DistanceField> reference,
                                                   const ExecutionContext& execution = {});

// Steps 1 and 2 at once, for a query whose reference is not at hand: the same answer, bit for
// bit, and the reference it computed in `*reference` (for a caller's cache). An open-boundary
// query goes through OpenBoundarySolver::ComputeWithReference, which with two threads or more
// in `execution` marches the reference beside the filled domain's march.
absl::StatusOr<DistanceAnswer> AnswerWithNewReference(
    const PreparedMesh& mesh, std::span<const SurfacePoint> sources, const DistanceOptions& options,
    const ExecutionContext& execution, std::span<const VertexId> stop_when_accepted,
    std::shared_ptr<const DistanceField>* reference);

// Step 3 of a target query: keeps only the values (and shadow bits, and counts) at `targets`,
// in order, and lets go of the per-vertex fields. InvalidArgument for a target not on the mesh
// (ValidateTargets) or an answer restricted already.
absl::Status RestrictToTargets(const TriangleMesh& mesh, std::span<const SurfacePoint> targets,
                               DistanceAnswer& answer);

// Every step: validation, the reference, the answer, and with `targets` (not empty) the
// reference march stopped where TargetStopVertices allows and the answer restricted to them.
absl::StatusOr<DistanceAnswer> AnswerDistanceQuery(const PreparedMesh& mesh,
                                                   std::span<const SurfacePoint> sources,
                                                   const DistanceOptions& options,
                                                   const ExecutionContext& execution = {},
                                                   std::span<const SurfacePoint> targets = {});

}  // namespace geodesic
