#include "core/geodesic_path.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "absl/strings/str_format.h"
#include "core/face_layout.h"
#include "core/filled_domain.h"
#include "core/prepared_mesh.h"
#include "core/status_macros.h"

namespace geodesic {
namespace {

// Traces and straightens one path on `surface` (the mesh, or the filled domain) whose field is
// `field`; faces from `first_fill_face` on are fills.
template <typename Surface>
absl::StatusOr<GeodesicPath> TraceOne(const Surface& surface, std::span<const double> field,
                                      std::size_t first_fill_face,
                                      std::span<const SurfacePoint> sources,
                                      const SurfacePoint& target,
                                      const GeodesicPathOptions& options) {
  GeodesicPath path;
  ASSIGN_OR_RETURN(GradientTrace trace,
                   TraceFieldGradient(surface, field, target, sources, options.trace));
  path.source = trace.source;
  for (std::size_t i = 1; i < trace.points.size(); ++i) {
    const FaceId f = trace.points[i].face;
    path.traced_length += Distance(PositionOf(surface, SurfacePoint{trace.points[i - 1]}),
                                   PositionOf(surface, SurfacePoint{trace.points[i]})) *
                          face_layout::FaceScale(surface, f);
  }
  std::vector<FacePoint> points;
  if (options.straighten) {
    ASSIGN_OR_RETURN(StraightPath straight,
                     StraightenInCorridor(surface, field, std::move(trace.corridor), target,
                                          sources[trace.source], options.straightening));
    points = std::move(straight.points);
  } else {
    points = std::move(trace.points);
  }
  for (std::size_t i = 0; i < points.size(); ++i) {
    PathPoint p;
    p.face = points[i].face;
    p.barycentric = points[i].barycentric;
    p.position = PositionOf(surface, SurfacePoint{points[i]});
    if (i > 0) {
      p.across_hole = p.face >= first_fill_face;
      const double step = Distance(path.points.back().position, p.position) *
                          face_layout::FaceScale(surface, p.face);
      path.length += step;
      if (p.across_hole) path.across_hole_length += step;
    }
    path.points.push_back(p);
  }
  return path;
}

// How much longer than the field's value at its target a path must be to be traced again: twice
// the field's median error at a target on the shared meshes (0.22 % against exact distance,
// bench/path_accuracy). A path within the field's own error of its value has no route to gain
// that a retrace would find (on the shared meshes those below it gained at most 0.03 %), and a
// retrace costs a march.
constexpr double kRetraceExcess = 0.004;

// How much longer than the path being replaced a route may be and still be looked for: a margin
// over the forward field's own error (about a percent), which the confinement below reads.
constexpr double kRetraceSlack = 0.05;

// The path from `source` to `target` traced the other way: along a plain FMM march from the
// target that stops once the source is final, from the source, then turned round so it runs
// from the target to the source like the path it may replace. A shorter route than `length`
// only passes through vertices x with d(source, x) + |x - target| <= length, d(source, .) read
// from `forward` (the field the first path descended) with kRetraceSlack of margin: the march
// is confined to them, an ellipse about the two ends rather than the ball around the target.
absl::StatusOr<GeodesicPath> RetraceFromSource(const PreparedMesh& mesh,
                                               std::span<const double> forward, double length,
                                               const SurfacePoint& source,
                                               const SurfacePoint& target,
                                               const GeodesicPathOptions& options) {
  const TriangleMesh& surface = mesh.mesh();
  const Vec3 target_position = PositionOf(surface, target);
  const double reach = length * (1 + kRetraceSlack);
  std::vector<std::uint8_t> region(surface.num_vertices(), 0);
  for (VertexId v = 0; v < surface.num_vertices(); ++v) {
    region[v] = forward[v] + Distance(surface.position(v), target_position) <= reach;
  }
  // And one ring more, so the faces the descent crosses near the region's edge have their
  // corners' values.
  std::vector<std::uint8_t> grown = region;
  for (FaceId f = 0; f < surface.num_faces(); ++f) {
    const Triangle& t = surface.triangle(f);
    if (region[t[0]] || region[t[1]] || region[t[2]]) grown[t[0]] = grown[t[1]] = grown[t[2]] = 1;
  }
  region = std::move(grown);
  // The source's faces must have every corner final, or the descent cannot start there: the
  // march stops once the vertices of those faces are accepted, and they are in its region.
  std::vector<VertexId> stops;
  for (VertexId v :
       TargetStopVertices(mesh, DistanceMethod::kFastMarching, std::span(&source, 1))) {
    for (HalfedgeId corner : surface.vertex_corners(v)) {
      for (VertexId u : surface.triangle(TriangleMesh::face_of(corner))) {
        stops.push_back(u);
        region[u] = 1;
      }
    }
    stops.push_back(v);
    region[v] = 1;
  }
  FastMarchingOptions march;
  march.stop_when_accepted = stops;
  march.confine_to = region;
  march.execution = options.execution;
  ASSIGN_OR_RETURN(const DistanceField field,
                   mesh.fast_marching().Compute(std::span(&target, 1), march));
  ASSIGN_OR_RETURN(GeodesicPath path, TraceOne(surface, field.distance, surface.num_faces(),
                                               std::span(&target, 1), source, options));
  std::reverse(path.points.begin(), path.points.end());
  return path;
}

}  // namespace

absl::StatusOr<std::vector<GeodesicPath>> TraceGeodesicPaths(const PreparedMesh& mesh,
                                                             std::span<const SurfacePoint> sources,
                                                             const DistanceAnswer& answer,
                                                             std::span<const SurfacePoint> targets,
                                                             const GeodesicPathOptions& options) {
  const TriangleMesh& surface = mesh.mesh();
  RETURN_IF_ERROR(ValidateSources(surface, sources));
  RETURN_IF_ERROR(ValidateTargets(surface, targets));
  const std::span<const double> distance = answer.distance();
  if (distance.size() != surface.num_vertices()) {
    return absl::InvalidArgumentError(
        "paths need the whole field, not an answer restricted to targets");
  }
  // A hole-aware field across fills lives on the filled domain: the mesh's values, then the
  // fills'.
  const FilledDomain* domain = nullptr;
  std::vector<double> domain_field;
  if (!answer.uses_reference_values && !answer.open_boundary.fill_distance.empty()) {
    domain = mesh.open_boundary().filled_domain();
  }
  if (domain != nullptr) {
    domain_field.assign(distance.begin(), distance.end());
    domain_field.insert(domain_field.end(), answer.open_boundary.fill_distance.begin(),
                        answer.open_boundary.fill_distance.end());
    if (domain_field.size() != domain->mesh().num_vertices()) {
      return absl::InternalError("the field does not match the filled domain");
    }
  }

  std::vector<GeodesicPath> paths;
  paths.reserve(targets.size());
  for (std::size_t i = 0; i < targets.size(); ++i) {
    RETURN_IF_ERROR(options.execution.CheckNotCancelled("path computation"));
    const double value = ValueAt(surface, distance, targets[i]);
    if (!std::isfinite(value)) {
      GeodesicPath unreached;
      unreached.field_value = value;
      unreached.unreached = absl::StrFormat(
          "target %d is reached from no source (another component, or beyond max_distance)", i);
      paths.push_back(std::move(unreached));
      continue;
    }
    absl::StatusOr<GeodesicPath> path =
        domain != nullptr
            ? TraceOne(domain->mesh(), domain_field, surface.num_faces(), sources, targets[i],
                       options)
            : TraceOne(surface, distance, surface.num_faces(), sources, targets[i], options);
    if (!path.ok()) {
      return absl::Status(path.status().code(),
                          absl::StrFormat("target %d: %s", i, path.status().message()));
    }
    path->field_value = value;
    if (options.retrace_long_paths && domain == nullptr && answer.uses_reference_values &&
        path->length > value * (1 + kRetraceExcess)) {
      absl::StatusOr<GeodesicPath> retraced = RetraceFromSource(
          mesh, distance, path->length, sources[path->source], targets[i], options);
      // A retrace is a second opinion: one that cannot be traced (its confined field ends where
      // the descent would go on) leaves the first path, and only a cancel stops the call.
      if (absl::IsCancelled(retraced.status())) return retraced.status();
      if (retraced.ok() && retraced->length < path->length) {
        retraced->source = path->source;
        retraced->field_value = value;
        path = std::move(retraced);
      }
    }
    paths.push_back(*std::move(path));
  }
  return paths;
}

absl::StatusOr<std::vector<GeodesicPath>> ComputeGeodesicPaths(
    const PreparedMesh& mesh, std::span<const SurfacePoint> sources,
    const DistanceOptions& distance_options, std::span<const SurfacePoint> targets,
    const GeodesicPathOptions& options) {
  RETURN_IF_ERROR(ValidateTargets(mesh.mesh(), targets));
  ASSIGN_OR_RETURN(const DistanceAnswer answer,
                   AnswerDistanceQuery(mesh, sources, distance_options, options.execution));
  return TraceGeodesicPaths(mesh, sources, answer, targets, options);
}

}  // namespace geodesic
