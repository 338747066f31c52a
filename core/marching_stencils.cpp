#include "core/marching_stencils.h"

#include <algorithm>
#include <cmath>

#include "core/obtuse_unfolding.h"

namespace geodesic {

StencilGeometry GeometryFromLengths(double pq, double pc, double qc) {
  StencilGeometry g;
  g.pq = pq;
  g.pc = pc;
  g.qc = qc;
  g.cx = (pq * pq + pc * pc - qc * qc) / (2 * pq);
  g.cy = std::sqrt(std::max(0.0, pc * pc - g.cx * g.cx));
  return g;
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
