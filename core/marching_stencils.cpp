#include "core/marching_stencils.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace geodesic {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Unfolding steps tried per obtuse corner. Each step crosses one more triangle; on the meshes we
// ship, nearly all corners resolve within 3 steps, and corners that need more sit on slivers
// whose strips curve away anyway.
constexpr int kMaxUnfoldSteps = 12;
// Relative slack of the sign tests below. Their thresholds are where a grid's geometry sits
// exactly (a right angle, a source on the line of an edge), and there round-off, and so the
// mesh's scale, decided: a flat grid scaled by 3 split other corners than the unit grid and its
// distances moved by up to 2.5 %. With the slack a right angle is never split (splitting all
// of a grid's corners more than doubled its prepared memory and slowed its march by 60 %); the
// borderline cases go the same way at every scale.
constexpr double kRelativeSlack = 1e-12;

struct Point2 {
  double x = 0, y = 0;
};
Point2 operator-(Point2 a, Point2 b) { return {a.x - b.x, a.y - b.y}; }
double Dot2(Point2 a, Point2 b) { return a.x * b.x + a.y * b.y; }
double Cross2(Point2 a, Point2 b) { return a.x * b.y - a.y * b.x; }
double Length2(Point2 a) { return std::sqrt(Dot2(a, a)); }

// Length of the edge (a, b) of face f, which must have both vertices.
double EdgeLengthInFace(const TriangleMesh& mesh, FaceId f, VertexId a, VertexId b) {
  const Triangle& t = mesh.triangle(f);
  for (int k = 0; k < 3; ++k) {
    const VertexId u = t[k], w = t[(k + 1) % 3];
    if ((u == a && w == b) || (u == b && w == a))
      return mesh.edge_length(TriangleMesh::halfedge(f, k));
  }
  return kInf;
}

// The half-edge of face f along edge (a, b).
HalfedgeId HalfedgeInFace(const TriangleMesh& mesh, FaceId f, VertexId a, VertexId b) {
  const Triangle& t = mesh.triangle(f);
  for (int k = 0; k < 3; ++k) {
    const VertexId u = t[k], w = t[(k + 1) % 3];
    if ((u == a && w == b) || (u == b && w == a)) return TriangleMesh::halfedge(f, k);
  }
  return kInvalidIndex;
}

VertexId ThirdVertex(const Triangle& t, VertexId a, VertexId b) {
  for (VertexId v : t) {
    if (v != a && v != b) return v;
  }
  return kInvalidIndex;
}

// Places R with |PR| = pr and |QR| = qr on the side of line PQ opposite to `away`.
Point2 Unfold(Point2 P, Point2 Q, double pr, double qr, Point2 away) {
  const Point2 e = Q - P;
  const double len = Length2(e);
  const double along = (pr * pr - qr * qr + len * len) / (2 * len);
  const double height = std::sqrt(std::max(0.0, pr * pr - along * along));
  Point2 normal{-e.y / len, e.x / len};
  if (Dot2(away - P, normal) > 0) normal = {-normal.x, -normal.y};
  return {P.x + along * e.x / len + height * normal.x, P.y + along * e.y / len + height * normal.y};
}

StencilGeometry GeometryFromPoints(Point2 p, Point2 q, Point2 c) {
  return GeometryFromLengths(Length2(q - p), Length2(c - p), Length2(c - q));
}

}  // namespace

StencilGeometry GeometryFromLengths(double pq, double pc, double qc) {
  StencilGeometry g;
  g.pq = pq;
  g.pc = pc;
  g.qc = qc;
  g.cx = (pq * pq + pc * pc - qc * qc) / (2 * pq);
  g.cy = std::sqrt(std::max(0.0, pc * pc - g.cx * g.cx));
  return g;
}

StencilGeometry CornerGeometry(const TriangleMesh& mesh, FaceId f, int target_corner) {
  // Half-edge 3f + k runs from corner k to corner k + 1: c -> p, p -> q, q -> c.
  const HalfedgeId base = 3 * f;
  const double pc = mesh.edge_length(base + target_corner);
  const double pq = mesh.edge_length(base + (target_corner + 1) % 3);
  const double qc = mesh.edge_length(base + (target_corner + 2) % 3);
  return GeometryFromLengths(pq, pc, qc);
}

TriangleUpdate UpdateFromEdge(const StencilGeometry& g, double dp, double dq, UpdateRule rule) {
  const double via_p = dp + g.pc;
  const double via_q = dq + g.qc;
  TriangleUpdate result{via_p <= via_q ? via_p : via_q,
                        via_p <= via_q ? UpdateKind::kPivotP : UpdateKind::kPivotQ, kInf};
  if (rule == UpdateRule::kVirtualSource) {
    // The source S seen from edge pq: |Sp| = dp, |Sq| = dq, on the side away from c.
    const double sx = (dp * dp - dq * dq + g.pq * g.pq) / (2 * g.pq);
    const double sy_squared = dp * dp - sx * sx;
    // |dp - dq| > |pq|: no such point (up to round-off, which leaves S on the line pq).
    if (!(sy_squared >= -kRelativeSlack * dp * dp)) return result;
    const double sy = -std::sqrt(std::max(0.0, sy_squared));
    const double dx = g.cx - sx;
    const double dy = g.cy - sy;
    const double value = std::sqrt(dx * dx + dy * dy);
    result.wavefront_value = value;
    // Causality: the ray S -> c crosses the x axis between p and q.
    if (dy > 0) {
      const double crossing = sx - dx * sy / dy;
      if (crossing >= 0 && crossing <= g.pq && value < result.value) {
        result.value = value;
        result.kind = UpdateKind::kWavefront;
      }
    }
    return result;
  }
  // Planar update: d(x) = n . x + dp with |n| = 1, n_x = (dq - dp) / |pq|, n_y > 0.
  const double nx = (dq - dp) / g.pq;
  if (!(std::abs(nx) <= 1)) return result;
  const double ny = std::sqrt(1 - nx * nx);
  const double value = dp + nx * g.cx + ny * g.cy;
  result.wavefront_value = value;
  if (ny > 0) {
    // Trace the characteristic back from c to the x axis.
    const double crossing = g.cx - nx * g.cy / ny;
    if (crossing >= 0 && crossing <= g.pq && value < result.value) {
      result.value = value;
      result.kind = UpdateKind::kWavefront;
    }
  }
  return result;
}

MarchingStencils::MarchingStencils(const TriangleMesh& mesh) {
  const std::size_t nf = mesh.num_faces();
  corner_split_.assign(3 * nf, 0);
  for (FaceId f = 0; f < nf; ++f) {
    const Triangle& t = mesh.triangle(f);
    for (int k = 0; k < 3; ++k) {
      const StencilGeometry g = CornerGeometry(mesh, f, k);
      // Obtuse at c: |pc|^2 + |qc|^2 < |pq|^2, by more than round-off (a right angle is not).
      if (!(g.pc * g.pc + g.qc * g.qc < g.pq * g.pq * (1 - kRelativeSlack))) continue;
      ++num_obtuse_corners_;
      const VertexId c = t[k], p = t[(k + 1) % 3], q = t[(k + 2) % 3];
      const Point2 c2{g.cx, g.cy}, p2{0, 0}, q2{g.pq, 0};
      // Walk the strip of triangles beyond pq. (P, Q) is the current edge, P on p's side.
      VertexId P = p, Q = q;
      Point2 P2 = p2, Q2 = q2, behind = c2;
      FaceId face = f;
      for (int step = 0; step < kMaxUnfoldSteps; ++step) {
        const HalfedgeId h = HalfedgeInFace(mesh, face, P, Q);
        const HalfedgeId o = mesh.opposite(h);
        if (o == kInvalidIndex) break;  // the strip ends at a boundary edge
        const FaceId next = TriangleMesh::face_of(o);
        const VertexId R = ThirdVertex(mesh.triangle(next), P, Q);
        if (R == c) break;  // wrapped around a vertex of low degree
        const Point2 R2 = Unfold(P2, Q2, EdgeLengthInFace(mesh, next, P, R),
                                 EdgeLengthInFace(mesh, next, Q, R), behind);
        const Point2 u = R2 - c2;
        const double slack = kRelativeSlack * Length2(u);
        const bool within_p = Dot2(u, p2 - c2) >= -slack * g.pc;  // angle(p c R) <= 90 degrees
        const bool within_q = Dot2(u, q2 - c2) >= -slack * g.qc;  // angle(R c q) <= 90 degrees
        if (within_p && within_q && Cross2(p2 - c2, u) * Cross2(u, q2 - c2) > 0) {
          virtual_.push_back({c, p, R, GeometryFromPoints(p2, R2, c2)});
          virtual_.push_back({c, R, q, GeometryFromPoints(R2, q2, c2)});
          corner_split_[3 * f + k] = 1;
          ++num_split_corners_;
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
    }
  }
  // Index the virtual stencils by their two known vertices.
  by_vertex_offsets_.assign(mesh.num_vertices() + 1, 0);
  for (const VirtualStencil& s : virtual_) {
    ++by_vertex_offsets_[s.p + 1];
    ++by_vertex_offsets_[s.q + 1];
  }
  for (std::size_t v = 0; v < mesh.num_vertices(); ++v) {
    by_vertex_offsets_[v + 1] += by_vertex_offsets_[v];
  }
  by_vertex_.resize(by_vertex_offsets_.back());
  std::vector<std::uint32_t> fill(by_vertex_offsets_.begin(), by_vertex_offsets_.end() - 1);
  for (std::uint32_t i = 0; i < virtual_.size(); ++i) {
    by_vertex_[fill[virtual_[i].p]++] = i;
    by_vertex_[fill[virtual_[i].q]++] = i;
  }
}

std::size_t MarchingStencils::memory_bytes() const {
  return sizeof(*this) + corner_split_.capacity() + virtual_.capacity() * sizeof(VirtualStencil) +
         (by_vertex_offsets_.capacity() + by_vertex_.capacity()) * sizeof(std::uint32_t);
}

}  // namespace geodesic
