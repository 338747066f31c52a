// The local update of fast marching, and the per-mesh stencils it runs on.
//
// A stencil is a planar triangle (p, q, c) laid out in a chart with p = (0, 0), q = (|pq|, 0) and
// the target c = (cx, cy), cy > 0. Real stencils are the mesh's own corners; virtual stencils
// replace an obtuse corner by two acute ones whose far vertex was found by unfolding the
// neighbouring triangles (Kimmel and Sethian 1998).
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "core/triangle_mesh.h"

namespace geodesic {

enum class UpdateRule {
  kVirtualSource,  // unfold the point source S with |Sp| = d(p), |Sq| = d(q); d(c) = |Sc|
  kPlanar,         // linear field with unit gradient through d(p), d(q)
};

struct StencilGeometry {
  double pq = 0;  // |pq|
  double pc = 0;  // |pc|
  double qc = 0;  // |qc|
  double cx = 0;  // target position in the chart
  double cy = 0;
};

// Relative slack of the stencils' sign tests. Their thresholds are where a grid's geometry sits
// exactly (a right angle, a source on the line of an edge), and there round-off, and so the
// mesh's scale, decided: a flat grid scaled by 3 split other corners than the unit grid and its
// distances moved by up to 2.5 %. With the slack a right angle is never split (splitting all
// of a grid's corners more than doubled its prepared memory and slowed its march by 60 %); the
// borderline cases go the same way at every scale.
inline constexpr double kStencilRelativeSlack = 1e-12;

StencilGeometry GeometryFromLengths(double pq, double pc, double qc);

// Geometry of the corner at `target_corner` (0, 1, 2) of face f: c is that corner, p the next
// and q the one after. `Surface` is a TriangleMesh or anything with its triangle() and
// edge_length() (extended_mesh.h).
template <typename Surface>
StencilGeometry CornerGeometry(const Surface& mesh, FaceId f, int target_corner) {
  // Half-edge 3f + k runs from corner k to corner k + 1: c -> p, p -> q, q -> c.
  const HalfedgeId base = 3 * f;
  const double pc = mesh.edge_length(base + target_corner);
  const double pq = mesh.edge_length(base + (target_corner + 1) % 3);
  const double qc = mesh.edge_length(base + (target_corner + 2) % 3);
  return GeometryFromLengths(pq, pc, qc);
}

enum class UpdateKind : std::uint8_t {
  kWavefront,  // the two-point update was causal: d(c) = |Sc| (or the planar value)
  kPivotP,     // fell back to d(p) + |pc|: the wave restarted at p
  kPivotQ,     // fell back to d(q) + |qc|
};

struct TriangleUpdate {
  double value;
  UpdateKind kind;
  // The value the wavefront model gives even when it is not causal (for the virtual source,
  // |Sc|; +inf when the source cannot be unfolded because |d(p) - d(q)| > |pq|).
  double wavefront_value;
};

// The two-point update of c from known d(p), d(q). Inline: it runs a few times per vertex of
// every march.
inline TriangleUpdate UpdateFromEdge(const StencilGeometry& g, double dp, double dq,
                                     UpdateRule rule) {
  const double via_p = dp + g.pc;
  const double via_q = dq + g.qc;
  TriangleUpdate result{via_p <= via_q ? via_p : via_q,
                        via_p <= via_q ? UpdateKind::kPivotP : UpdateKind::kPivotQ,
                        std::numeric_limits<double>::infinity()};
  if (rule == UpdateRule::kVirtualSource) {
    // The source S seen from edge pq: |Sp| = dp, |Sq| = dq, on the side away from c.
    const double sx = (dp * dp - dq * dq + g.pq * g.pq) / (2 * g.pq);
    const double sy_squared = dp * dp - sx * sx;
    // |dp - dq| > |pq|: no such point (up to round-off, which leaves S on the line pq).
    if (!(sy_squared >= -kStencilRelativeSlack * dp * dp)) return result;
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

struct VirtualStencil {
  VertexId target;
  VertexId p;
  VertexId q;
  StencilGeometry geometry;
};

class MarchingStencils {
 public:
  // Finds, for every obtuse corner whose opposite edge is interior, the unfolded vertex in its
  // acute section (up to a few unfolding steps; boundary edges stop the search).
  explicit MarchingStencils(const TriangleMesh& mesh);

  // True when the direct two-point update at corner h (3 * face + corner) is replaced by
  // virtual stencils.
  bool corner_is_split(HalfedgeId corner) const { return corner_split_[corner] != 0; }
  // Virtual stencils in which v is p or q.
  std::span<const std::uint32_t> virtual_stencils_of(VertexId v) const {
    return {by_vertex_.data() + by_vertex_offsets_[v],
            by_vertex_.data() + by_vertex_offsets_[v + 1]};
  }
  const VirtualStencil& virtual_stencil(std::uint32_t i) const { return virtual_[i]; }
  // The virtual stencils in order: those of face f's corner k come before those of later
  // corners, two per split corner.
  std::size_t num_virtual_stencils() const { return virtual_.size(); }
  // The obtuse corners whose unfolding ended at a boundary edge, in increasing order: the only
  // ones that unfold differently once faces are added beyond the boundary (extended_mesh.h).
  std::span<const HalfedgeId> corners_reaching_boundary() const {
    return corners_reaching_boundary_;
  }
  std::size_t num_split_corners() const { return num_split_corners_; }
  std::size_t num_obtuse_corners() const { return num_obtuse_corners_; }
  std::size_t memory_bytes() const;

 private:
  std::vector<std::uint8_t> corner_split_;
  std::vector<VirtualStencil> virtual_;
  std::vector<std::uint32_t> by_vertex_offsets_;
  std::vector<std::uint32_t> by_vertex_;
  std::vector<HalfedgeId> corners_reaching_boundary_;
  std::size_t num_split_corners_ = 0;
  std::size_t num_obtuse_corners_ = 0;
};

}  // namespace geodesic
