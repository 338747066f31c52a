#include "core/surface_point.h"

#include <cmath>

#include "absl/strings/str_format.h"

namespace geodesic {

absl::Status ValidateSurfacePoint(const TriangleMesh& mesh, const SurfacePoint& point) {
  if (const VertexId* v = std::get_if<VertexId>(&point.location)) {
    if (*v >= mesh.num_vertices()) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "vertex %d is out of range: the mesh has %d vertices", *v, mesh.num_vertices()));
    }
    return absl::OkStatus();
  }
  const FacePoint& p = std::get<FacePoint>(point.location);
  if (p.face >= mesh.num_faces()) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "face %d is out of range: the mesh has %d faces", p.face, mesh.num_faces()));
  }
  double sum = 0;
  for (int k = 0; k < 3; ++k) {
    const double b = p.barycentric[k];
    if (!std::isfinite(b) || b < 0 || b > 1) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "barycentric coordinate %d of the point in face %d is %g; each must be in [0, 1]", k,
          p.face, b));
    }
    sum += b;
  }
  if (std::abs(sum - 1.0) > 1e-9) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "barycentric coordinates (%.17g, %.17g, %.17g) of the point in face %d sum to %.17g, "
        "not 1",
        p.barycentric[0], p.barycentric[1], p.barycentric[2], p.face, sum));
  }
  return absl::OkStatus();
}

}  // namespace geodesic
