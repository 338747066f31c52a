// One location type for sources: a vertex, or a point inside a face given by barycentric
// coordinates. A vertex source is the special case.
#pragma once

#include <array>
#include <variant>

#include "absl/status/status.h"
#include "core/triangle_mesh.h"

namespace geodesic {

struct FacePoint {
  FaceId face = 0;
  // Barycentric coordinates for the face's corners in order; each in [0, 1], summing to 1
  // (within 1e-9).
  std::array<double, 3> barycentric = {1.0 / 3, 1.0 / 3, 1.0 / 3};
};

struct SurfacePoint {
  std::variant<VertexId, FacePoint> location;

  static SurfacePoint AtVertex(VertexId v) { return {v}; }
  static SurfacePoint InFace(FaceId f, std::array<double, 3> b) { return {FacePoint{f, b}}; }
};

// InvalidArgument naming the problem when the point does not lie on the mesh: vertex or face out
// of range, a non-finite or negative barycentric coordinate, or coordinates not summing to 1.
absl::Status ValidateSurfacePoint(const TriangleMesh& mesh, const SurfacePoint& point);

// Position in space of a valid surface point. `Surface` is a TriangleMesh or anything with its
// position() and triangle() (extended_mesh.h).
template <typename Surface>
Vec3 PositionOf(const Surface& mesh, const SurfacePoint& point) {
  if (const VertexId* v = std::get_if<VertexId>(&point.location)) return mesh.position(*v);
  const FacePoint& p = std::get<FacePoint>(point.location);
  const Triangle& t = mesh.triangle(p.face);
  return p.barycentric[0] * mesh.position(t[0]) + p.barycentric[1] * mesh.position(t[1]) +
         p.barycentric[2] * mesh.position(t[2]);
}

}  // namespace geodesic
