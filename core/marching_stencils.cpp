#include "core/marching_stencils.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/obtuse_unfolding.h"

namespace geodesic {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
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

MarchingStencils::MarchingStencils(const TriangleMesh& mesh) {
  const std::size_t nf = mesh.num_faces();
  corner_split_.assign(3 * nf, 0);
  for (FaceId f = 0; f < nf; ++f) {
    for (int k = 0; k < 3; ++k) {
      const unfolding::CornerUnfolding corner = unfolding::UnfoldCorner(mesh, f, k);
      if (!corner.obtuse) continue;
      ++num_obtuse_corners_;
      if (corner.reached_boundary) corners_reaching_boundary_.push_back(3 * f + k);
      if (!corner.split) continue;
      virtual_.push_back(corner.stencils[0]);
      virtual_.push_back(corner.stencils[1]);
      corner_split_[3 * f + k] = 1;
      ++num_split_corners_;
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
         (by_vertex_offsets_.capacity() + by_vertex_.capacity()) * sizeof(std::uint32_t) +
         corners_reaching_boundary_.capacity() * sizeof(HalfedgeId);
}

}  // namespace geodesic
