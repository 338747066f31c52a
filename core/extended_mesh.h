// A mesh extended by extra vertices and faces (the fills of its holes, filled_domain.h), as fast
// marching sees it, without copying the mesh: the mesh's arrays and marching stencils are read in
// place and only the extra part, and what it changes, is stored.
//
// Every accessor answers what a TriangleMesh of the mesh's faces followed by the extra faces
// (and its MarchingStencils) would answer, in the same order, so a march over the extension is,
// bit for bit, the march over that mesh (tests/filled_domain_test.cpp checks it). The extension
// costs memory in proportion to the extra part, not to the mesh.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "core/marching_stencils.h"
#include "core/triangle_mesh.h"

namespace geodesic {

class ExtendedMesh {
 public:
  // `mesh` must outlive the result (and not move). The extra vertices are numbered after the
  // mesh's, the extra faces after its faces; an extra face may use mesh and extra vertices, and
  // is measured extra_face_scale[i] times longer (a per-face metric, as
  // TriangleMesh::WithScaledFaceMetric). InvalidArgument, naming the first offender, unless the
  // mesh with the extra faces is a valid mesh (TriangleMesh::Create's rules): the extra faces
  // must be valid among themselves and meet the mesh only at its boundary, along boundary edges
  // and without a vertex where two fans touch.
  static absl::StatusOr<ExtendedMesh> Create(const TriangleMesh& mesh,
                                             std::vector<Vec3> extra_positions,
                                             std::vector<Triangle> extra_triangles,
                                             std::vector<double> extra_face_scale);

  const TriangleMesh& base() const { return *mesh_; }
  std::size_t num_vertices() const { return base_vertices_ + extra_positions_.size(); }
  std::size_t num_faces() const { return base_faces_ + extra_triangles_.size(); }

  const Vec3& position(VertexId v) const {
    return v < base_vertices_ ? mesh_->position(v) : extra_positions_[v - base_vertices_];
  }
  const Triangle& triangle(FaceId f) const {
    return f < base_faces_ ? mesh_->triangle(f) : extra_triangles_[f - base_faces_];
  }
  double edge_length(HalfedgeId h) const {
    return h < 3 * base_faces_ ? mesh_->edge_length(h) : extra_edge_lengths_[h - 3 * base_faces_];
  }
  HalfedgeId opposite(HalfedgeId h) const;
  // The faces around v (mesh faces first, then extra ones, each in face order), each as the
  // half-edge whose corner is v.
  std::span<const HalfedgeId> vertex_corners(VertexId v) const {
    if (v < base_vertices_) {
      // Only boundary vertices of the mesh can have extra faces around them.
      if (!mesh_->is_boundary_vertex(v)) return mesh_->vertex_corners(v);
      const std::size_t joined = JoinedIndex(v);
      if (joined == kInvalidIndex) return mesh_->vertex_corners(v);
      return OwnCorners(joined);
    }
    return OwnCorners(joined_vertices_.size() + (v - base_vertices_));
  }
  bool has_boundary() const { return boundary_halfedges_ > 0; }

  // The extension as one TriangleMesh: the mesh's vertices and faces, then the extra ones, the
  // extra faces measured with their scale. A full copy, for writing the filled mesh out.
  absl::StatusOr<TriangleMesh> ToMesh() const;

  // Bytes held beyond the mesh.
  std::size_t memory_bytes() const;

 private:
  ExtendedMesh() = default;

  // Index of mesh vertex v among the joined vertices, or kInvalidIndex.
  std::size_t JoinedIndex(VertexId v) const;
  std::span<const HalfedgeId> OwnCorners(std::size_t slot) const {
    return {corner_list_.data() + corner_offsets_[slot],
            corner_list_.data() + corner_offsets_[slot + 1]};
  }

  const TriangleMesh* mesh_ = nullptr;
  std::size_t base_vertices_ = 0;
  std::size_t base_faces_ = 0;
  std::vector<Vec3> extra_positions_;
  std::vector<Triangle> extra_triangles_;
  std::vector<double> extra_face_scale_;
  std::vector<double> extra_edge_lengths_;  // 3 per extra face, scaled
  std::vector<HalfedgeId> extra_opposite_;  // 3 per extra face
  // Boundary half-edges of the mesh with an extra face beyond them, and that face's half-edge,
  // sorted by the first.
  std::vector<std::pair<HalfedgeId, HalfedgeId>> joined_opposite_;
  // The mesh vertices that extra faces use (sorted); their corner lists, then those of the extra
  // vertices, in corner_offsets_ / corner_list_.
  std::vector<VertexId> joined_vertices_;
  std::vector<std::uint32_t> corner_offsets_;
  std::vector<HalfedgeId> corner_list_;
  std::size_t boundary_halfedges_ = 0;
};

// The marching stencils of an ExtendedMesh: the mesh's own, except where the extra faces change
// them. An obtuse corner of the mesh unfolds differently only when its unfolding reached the
// mesh's boundary (MarchingStencils::corners_reaching_boundary); those and the extra faces'
// corners are unfolded on the extension, and the vertices they touch get lists of their own, in
// the order the extension's MarchingStencils would list them.
class ExtendedStencils {
 public:
  // `base` must be the stencils of mesh.base(), and outlive the result.
  ExtendedStencils(const ExtendedMesh& mesh, const MarchingStencils& base);

  std::span<const std::uint32_t> virtual_stencils_of(VertexId v) const {
    if (v < base_vertices_ && !has_own_list_[v]) return base_->virtual_stencils_of(v);
    const std::size_t slot = OwnSlot(v);
    return {by_vertex_.data() + by_vertex_offsets_[slot],
            by_vertex_.data() + by_vertex_offsets_[slot + 1]};
  }
  const VirtualStencil& virtual_stencil(std::uint32_t i) const {
    return i < base_count_ ? base_->virtual_stencil(i) : own_[i - base_count_];
  }
  // Bytes held beyond the mesh's stencils.
  std::size_t memory_bytes() const;

 private:
  std::size_t OwnSlot(VertexId v) const;

  const MarchingStencils* base_ = nullptr;
  std::size_t base_vertices_ = 0;
  std::uint32_t base_count_ = 0;  // index of the first stencil of own_
  std::vector<VirtualStencil> own_;
  std::vector<bool> has_own_list_;      // per mesh vertex
  std::vector<VertexId> own_vertices_;  // mesh vertices with a list of their own, sorted
  // Lists of own_vertices_, then of every extra vertex, as indices (base ones below base_count_).
  std::vector<std::uint32_t> by_vertex_offsets_;
  std::vector<std::uint32_t> by_vertex_;
};

}  // namespace geodesic
