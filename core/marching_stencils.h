// The local update of fast marching, and the per-mesh stencils it runs on.
//
// A stencil is a planar triangle (p, q, c) laid out in a chart with p = (0, 0), q = (|pq|, 0) and
// the target c = (cx, cy), cy > 0. Real stencils are the mesh's own corners; virtual stencils
// replace an obtuse corner by two acute ones whose far vertex was found by unfolding the
// neighbouring triangles (Kimmel and Sethian 1998).
#pragma once

#include <cstddef>
#include <cstdint>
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

// Geometry of the corner at `target_corner` (0, 1, 2) of face f: c is that corner, p the next
// and q the one after.
StencilGeometry CornerGeometry(const TriangleMesh& mesh, FaceId f, int target_corner);
StencilGeometry GeometryFromLengths(double pq, double pc, double qc);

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

// The two-point update of c from known d(p), d(q).
TriangleUpdate UpdateFromEdge(const StencilGeometry& g, double dp, double dq, UpdateRule rule);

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
  std::size_t num_split_corners() const { return num_split_corners_; }
  std::size_t num_obtuse_corners() const { return num_obtuse_corners_; }
  std::size_t memory_bytes() const;

 private:
  std::vector<std::uint8_t> corner_split_;
  std::vector<VirtualStencil> virtual_;
  std::vector<std::uint32_t> by_vertex_offsets_;
  std::vector<std::uint32_t> by_vertex_;
  std::size_t num_split_corners_ = 0;
  std::size_t num_obtuse_corners_ = 0;
};

}  // namespace geodesic
