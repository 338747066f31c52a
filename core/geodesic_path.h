// Geodesic paths: from each target back to its nearest source, along a distance field of any
// method (distance_query.h). The field is descended (gradient_trace.h), which gives the strip
// of faces the path runs in, and the path is pulled taut in that strip
// (funnel_straightening.h); docs/benchmarks.md measures both against exact geodesics.
//
// A hole-aware (open-boundary) field on a mesh with holes lives on the filled domain
// (filled_domain.h): its paths may cross a hole on the hole's fill, and the stretches that do
// are marked. Plain FMM's paths walk around the holes.
#pragma once

#include <array>
#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/distance_query.h"
#include "core/execution_context.h"
#include "core/funnel_straightening.h"
#include "core/gradient_trace.h"
#include "core/surface_point.h"
#include "core/triangle_mesh.h"

namespace geodesic {

class PreparedMesh;

struct GeodesicPathOptions {
  // Pull the descent's strip taut; false keeps the descent's own polyline (for measuring what
  // the straightening buys).
  bool straighten = true;
  StraighteningOptions straightening;
  GradientTraceOptions trace;
  // A path along a plain FMM field (method fmm, or open-boundary on a closed mesh) that comes
  // out longer than the field's value at its target (by more than twice the field's typical
  // error, 0.4 %) went round a ridge of the field on the side the true geodesic does not take:
  // the descent picks a side where two routes nearly tie, and the funnel only shortens the path
  // within that side. Such a path is traced again the other way, from its source along a march
  // from its target confined to where a shorter route can run, and the shorter of the two is
  // kept (on the shared meshes it took the worst path of bench/path_accuracy from 1.0214 to
  // 1.0000 of the exact length; docs/benchmarks.md). Paths across holes (open-boundary fields
  // on the filled domain) are not retraced.
  bool retrace_long_paths = true;
  // Its cancel hook is polled between targets (and by the march of ComputeGeodesicPaths).
  ExecutionContext execution;
};

struct PathPoint {
  // A face of the mesh, or across a hole a face of its fill, numbered after the mesh's faces
  // as FilledDomain::FilledMesh() numbers them (what `geodesic fill` writes); the point's
  // barycentric coordinates there (a point on an edge or at a vertex has zeros).
  FaceId face = 0;
  std::array<double, 3> barycentric = {1, 0, 0};
  Vec3 position;
  // The segment from the previous point to this one lies on a hole's fill (false for the
  // first point).
  bool across_hole = false;
};

struct GeodesicPath {
  // From the target to the source reached; empty when the target is unreached. One point when
  // the target is a source.
  std::vector<PathPoint> points;
  // In the field's metric: lengths in space, except on a fill, whose faces count with the
  // fill's calibration stretch (FilledDomainOptions::calibrate), as the field measures them.
  double length = 0;
  double across_hole_length = 0;  // the part of `length` on fills
  double traced_length = 0;       // the descent's polyline, before straightening
  double field_value = 0;         // the field at the target (+inf when unreached)
  std::size_t source = 0;         // index of the source reached
  // Why there is no path (points empty), or empty.
  std::string unreached;
};

// The paths along `answer`, a whole-field answer (not restricted to targets) for `sources` on
// `mesh`. InvalidArgument for a target not on the mesh (ValidateTargets) or an answer
// restricted to targets; Cancelled when options.execution's hook fired; Internal when a
// descent ends nowhere. An unreached target (another component, beyond max_distance) gets an
// empty path that says why.
absl::StatusOr<std::vector<GeodesicPath>> TraceGeodesicPaths(
    const PreparedMesh& mesh, std::span<const SurfacePoint> sources, const DistanceAnswer& answer,
    std::span<const SurfacePoint> targets, const GeodesicPathOptions& options = {});

// The field (AnswerDistanceQuery, the whole mesh marched) and its paths, in one call.
absl::StatusOr<std::vector<GeodesicPath>> ComputeGeodesicPaths(
    const PreparedMesh& mesh, std::span<const SurfacePoint> sources,
    const DistanceOptions& distance_options, std::span<const SurfacePoint> targets,
    const GeodesicPathOptions& options = {});

}  // namespace geodesic
