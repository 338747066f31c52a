#include "core/geodesic_path.h"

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
