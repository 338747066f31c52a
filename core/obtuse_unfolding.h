// The unfolding of one obtuse corner (Kimmel and Sethian 1998): the walk along the strip of
// triangles beyond the corner's opposite edge until a vertex lies in the corner's acute section.
// A template over the surface it walks on, so that a mesh and a mesh extended by extra faces
// (extended_mesh.h) unfold their corners by the same steps. Internal to core.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/marching_stencils.h"
#include "core/triangle_mesh.h"

namespace geodesic::unfolding {

// Unfolding steps tried per obtuse corner. Each step crosses one more triangle; on the meshes we
// ship, nearly all corners resolve within 3 steps, and corners that need more sit on slivers
// whose strips curve away anyway.
inline constexpr int kMaxUnfoldSteps = 12;

struct Point2 {
  double x = 0, y = 0;
};
inline Point2 operator-(Point2 a, Point2 b) { return {a.x - b.x, a.y - b.y}; }
inline double Dot2(Point2 a, Point2 b) { return a.x * b.x + a.y * b.y; }
inline double Cross2(Point2 a, Point2 b) { return a.x * b.y - a.y * b.x; }
inline double Length2(Point2 a) { return std::sqrt(Dot2(a, a)); }

// Length of the edge (a, b) of face f, which must have both vertices.
template <typename Surface>
double EdgeLengthInFace(const Surface& mesh, FaceId f, VertexId a, VertexId b) {
  const Triangle& t = mesh.triangle(f);
  for (int k = 0; k < 3; ++k) {
    const VertexId u = t[k], w = t[(k + 1) % 3];
    if ((u == a && w == b) || (u == b && w == a))
      return mesh.edge_length(TriangleMesh::halfedge(f, k));
  }
  return std::numeric_limits<double>::infinity();
}

// The half-edge of face f along edge (a, b).
template <typename Surface>
HalfedgeId HalfedgeInFace(const Surface& mesh, FaceId f, VertexId a, VertexId b) {
  const Triangle& t = mesh.triangle(f);
  for (int k = 0; k < 3; ++k) {
    const VertexId u = t[k], w = t[(k + 1) % 3];
    if ((u == a && w == b) || (u == b && w == a)) return TriangleMesh::halfedge(f, k);
  }
  return kInvalidIndex;
}

inline VertexId ThirdVertex(const Triangle& t, VertexId a, VertexId b) {
  for (VertexId v : t) {
    if (v != a && v != b) return v;
  }
  return kInvalidIndex;
}

// Places R with |PR| = pr and |QR| = qr on the side of line PQ opposite to `away`.
inline Point2 Unfold(Point2 P, Point2 Q, double pr, double qr, Point2 away) {
  const Point2 e = Q - P;
  const double len = Length2(e);
  const double along = (pr * pr - qr * qr + len * len) / (2 * len);
  const double height = std::sqrt(std::max(0.0, pr * pr - along * along));
  Point2 normal{-e.y / len, e.x / len};
  if (Dot2(away - P, normal) > 0) normal = {-normal.x, -normal.y};
  return {P.x + along * e.x / len + height * normal.x, P.y + along * e.y / len + height * normal.y};
}

inline StencilGeometry GeometryFromPoints(Point2 p, Point2 q, Point2 c) {
  return GeometryFromLengths(Length2(q - p), Length2(c - p), Length2(c - q));
}

// What unfolding the corner k of face f found.
struct CornerUnfolding {
  bool obtuse = false;  // the corner is obtuse (by more than round-off)
  bool split = false;   // a vertex in its acute section was found: `stencils` replace it
  // The walk ended at a boundary edge: on a surface where that edge has a face beyond it (a
  // hole filled), it would go on.
  bool reached_boundary = false;
  VirtualStencil stencils[2];
};

template <typename Surface>
CornerUnfolding UnfoldCorner(const Surface& mesh, FaceId f, int k) {
  CornerUnfolding result;
  const StencilGeometry g = CornerGeometry(mesh, f, k);
  // Obtuse at c: |pc|^2 + |qc|^2 < |pq|^2, by more than round-off (a right angle is not).
  if (!(g.pc * g.pc + g.qc * g.qc < g.pq * g.pq * (1 - kStencilRelativeSlack))) return result;
  result.obtuse = true;
  const Triangle& t = mesh.triangle(f);
  const VertexId c = t[k], p = t[(k + 1) % 3], q = t[(k + 2) % 3];
  const Point2 c2{g.cx, g.cy}, p2{0, 0}, q2{g.pq, 0};
  // Walk the strip of triangles beyond pq. (P, Q) is the current edge, P on p's side.
  VertexId P = p, Q = q;
  Point2 P2 = p2, Q2 = q2, behind = c2;
  FaceId face = f;
  for (int step = 0; step < kMaxUnfoldSteps; ++step) {
    const HalfedgeId h = HalfedgeInFace(mesh, face, P, Q);
    const HalfedgeId o = mesh.opposite(h);
    if (o == kInvalidIndex) {  // the strip ends at a boundary edge
      result.reached_boundary = true;
      break;
    }
    const FaceId next = TriangleMesh::face_of(o);
    const VertexId R = ThirdVertex(mesh.triangle(next), P, Q);
    if (R == c) break;  // wrapped around a vertex of low degree
    const Point2 R2 = Unfold(P2, Q2, EdgeLengthInFace(mesh, next, P, R),
                             EdgeLengthInFace(mesh, next, Q, R), behind);
    const Point2 u = R2 - c2;
    const double slack = kStencilRelativeSlack * Length2(u);
    const bool within_p = Dot2(u, p2 - c2) >= -slack * g.pc;  // angle(p c R) <= 90 degrees
    const bool within_q = Dot2(u, q2 - c2) >= -slack * g.qc;  // angle(R c q) <= 90 degrees
    if (within_p && within_q && Cross2(p2 - c2, u) * Cross2(u, q2 - c2) > 0) {
      result.stencils[0] = {c, p, R, GeometryFromPoints(p2, R2, c2)};
      result.stencils[1] = {c, R, q, GeometryFromPoints(R2, q2, c2)};
      result.split = true;
      break;
    }
    // R lies outside the acute section; the section stays on one side of the ray c -> R.
    if (!within_q) {  // R is too far towards p: continue across (R, Q)
      behind = P2;
      P = R;
      P2 = R2;
    } else {  // too far towards q: continue across (P, R)
      behind = Q2;
      Q = R;
      Q2 = R2;
    }
    face = next;
  }
  return result;
}

}  // namespace geodesic::unfolding
