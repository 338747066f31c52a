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

// Position in space of a valid surface point.
Vec3 PositionOf(const TriangleMesh& mesh, const SurfacePoint& point);

}  // namespace geodesic
