// One face laid out in the plane, and what a path on faces needs of it: the gradient of a
// linear field, barycentric coordinates carried from face to face, corner angles and the face's
// metric scale. Templates over the surface (a TriangleMesh, or an ExtendedMesh with the holes'
// fills), so that a path descends and straightens the same way on both. Internal to core.
#pragma once

#include <array>
#include <cmath>
#include <optional>
#include <span>
#include <unordered_map>
#include <variant>
#include <vector>

#include "core/obtuse_unfolding.h"
#include "core/surface_point.h"
#include "core/triangle_mesh.h"

namespace geodesic::face_layout {

using unfolding::Cross2;
using unfolding::Dot2;
using unfolding::Length2;
using unfolding::Point2;

// Corner 0 at the origin, corner 1 on the +x axis, corner 2 above it, from the corners'
// positions (the shape of the face in space).
template <typename Surface>
std::array<Point2, 3> LayOutFace(const Surface& mesh, FaceId f) {
  const Triangle& t = mesh.triangle(f);
  const double l01 = Distance(mesh.position(t[0]), mesh.position(t[1]));
  const double l02 = Distance(mesh.position(t[0]), mesh.position(t[2]));
  const double l12 = Distance(mesh.position(t[1]), mesh.position(t[2]));
  const double x = (l01 * l01 + l02 * l02 - l12 * l12) / (2 * l01);
  return {Point2{0, 0}, Point2{l01, 0}, Point2{x, std::sqrt(std::max(0.0, l02 * l02 - x * x))}};
}

// The gradient of the linear function with values d[k] at the corners of a LayOutFace layout.
inline Point2 LinearGradient(const std::array<Point2, 3>& p, const std::array<double, 3>& d) {
  const double gx = (d[1] - d[0]) / p[1].x;
  return {gx, (d[2] - d[0] - gx * p[2].x) / p[2].y};
}

// How fast each barycentric coordinate changes moving along `direction` in the layout.
inline std::array<double, 3> BarycentricRates(const std::array<Point2, 3>& p, Point2 direction) {
  std::array<double, 3> rates{};
  for (int k = 0; k < 3; ++k) {
    std::array<double, 3> unit{};
    unit[k] = 1;
    rates[k] = Dot2(LinearGradient(p, unit), direction);
  }
  return rates;
}

inline Point2 PointAt(const std::array<Point2, 3>& p, const std::array<double, 3>& b) {
  return {b[0] * p[0].x + b[1] * p[1].x + b[2] * p[2].x,
          b[0] * p[0].y + b[1] * p[1].y + b[2] * p[2].y};
}

// The corner of face f at vertex v, or -1.
template <typename Surface>
int CornerOf(const Surface& mesh, FaceId f, VertexId v) {
  const Triangle& t = mesh.triangle(f);
  for (int k = 0; k < 3; ++k) {
    if (t[k] == v) return k;
  }
  return -1;
}

inline std::array<double, 3> CornerBarycentric(int k) {
  std::array<double, 3> b{};
  b[k] = 1;
  return b;
}

// The barycentric coordinates in face f of a surface point, when f holds every corner the point
// has weight on (the point lies on f's closure); nullopt otherwise.
template <typename Surface>
std::optional<std::array<double, 3>> BarycentricInFace(const Surface& mesh,
                                                       const SurfacePoint& point, FaceId f) {
  if (const VertexId* v = std::get_if<VertexId>(&point.location)) {
    const int k = CornerOf(mesh, f, *v);
    if (k < 0) return std::nullopt;
    return CornerBarycentric(k);
  }
  const FacePoint& p = std::get<FacePoint>(point.location);
  if (p.face == f) return p.barycentric;
  std::array<double, 3> b{};
  const Triangle& t = mesh.triangle(p.face);
  for (int k = 0; k < 3; ++k) {
    if (p.barycentric[k] == 0) continue;
    const int corner = CornerOf(mesh, f, t[k]);
    if (corner < 0) return std::nullopt;
    b[corner] = p.barycentric[k];
  }
  return b;
}

// The angle of face f at its corner k, from the corners' positions.
template <typename Surface>
double CornerAngle(const Surface& mesh, FaceId f, int k) {
  const Triangle& t = mesh.triangle(f);
  const Vec3 a = mesh.position(t[(k + 1) % 3]) - mesh.position(t[k]);
  const Vec3 b = mesh.position(t[(k + 2) % 3]) - mesh.position(t[k]);
  return std::atan2(Norm(Cross(a, b)), Dot(a, b));
}

// How much longer the field's metric measures face f than its shape in space: 1 on a mesh's own
// faces, a fill's calibration stretch on a fill (TriangleMesh::WithScaledFaceMetric).
template <typename Surface>
double FaceScale(const Surface& mesh, FaceId f) {
  const Triangle& t = mesh.triangle(f);
  return mesh.edge_length(TriangleMesh::halfedge(f, 0)) /
         Distance(mesh.position(t[0]), mesh.position(t[1]));
}

// Number of vertices faces f and g share.
template <typename Surface>
int SharedVertexCount(const Surface& mesh, FaceId f, FaceId g) {
  int shared = 0;
  for (VertexId v : mesh.triangle(f)) shared += CornerOf(mesh, g, v) >= 0;
  return shared;
}

// Whether `face` may carry a path: every corner reached by the field.
template <typename Surface>
bool FieldCovers(const Surface& mesh, std::span<const double> field, FaceId face) {
  for (VertexId v : mesh.triangle(face)) {
    if (!std::isfinite(field[v])) return false;
  }
  return true;
}

// The faces strictly between `from` and `to` around their common vertex v, walking from `from`
// across its edge at v towards `first_step` (one of from's two other corners): nullopt when the
// walk meets the boundary, a face `usable` rejects, or comes back to `from` without meeting
// `to`.
template <typename Surface, typename Usable>
std::optional<std::vector<FaceId>> FanBetween(const Surface& mesh, VertexId v, FaceId from,
                                              FaceId to, VertexId first_step,
                                              const Usable& usable) {
  std::vector<FaceId> fan;
  FaceId face = from;
  VertexId across = first_step;  // the far end of the edge at v to cross next
  const std::size_t limit = mesh.vertex_corners(v).size();
  for (std::size_t step = 0; step <= limit; ++step) {
    const HalfedgeId h = unfolding::HalfedgeInFace(mesh, face, v, across);
    const HalfedgeId o = mesh.opposite(h);
    if (o == kInvalidIndex) return std::nullopt;
    const FaceId next = TriangleMesh::face_of(o);
    if (next == to) return fan;
    if (next == from || !usable(next)) return std::nullopt;
    fan.push_back(next);
    across = unfolding::ThirdVertex(mesh.triangle(next), v, across);
    face = next;
  }
  return std::nullopt;
}

// Cuts out every loop of a face sequence: where a face comes back, everything since its first
// visit goes. Consecutive faces that shared an edge still do.
inline void RemoveLoops(std::vector<FaceId>& faces) {
  std::vector<FaceId> kept;
  std::unordered_map<FaceId, std::size_t> position;
  for (FaceId f : faces) {
    if (auto it = position.find(f); it != position.end()) {
      for (std::size_t i = it->second + 1; i < kept.size(); ++i) position.erase(kept[i]);
      kept.resize(it->second + 1);
      continue;
    }
    position[f] = kept.size();
    kept.push_back(f);
  }
  faces = std::move(kept);
}

}  // namespace geodesic::face_layout
