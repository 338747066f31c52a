#include "core/extended_mesh.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <tuple>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/obtuse_unfolding.h"

namespace geodesic {

absl::StatusOr<ExtendedMesh> ExtendedMesh::Create(const TriangleMesh& mesh,
                                                  std::vector<Vec3> extra_positions,
                                                  std::vector<Triangle> extra_triangles,
                                                  std::vector<double> extra_face_scale) {
  const std::size_t nv = mesh.num_vertices(), nf = mesh.num_faces();
  const std::size_t total_vertices = nv + extra_positions.size();
  if (total_vertices >= kInvalidIndex || nf + extra_triangles.size() >= kInvalidIndex / 3) {
    return absl::InvalidArgumentError("the extended mesh is too large for 32-bit indices");
  }
  if (extra_face_scale.size() != extra_triangles.size()) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "%d face scales for %d extra faces", extra_face_scale.size(), extra_triangles.size()));
  }
  for (std::size_t i = 0; i < extra_triangles.size(); ++i) {
    if (!(extra_face_scale[i] > 0) || !std::isfinite(extra_face_scale[i])) {
      return absl::InvalidArgumentError(
          absl::StrFormat("extra face %d has scale %g; scales must be finite and positive", i,
                          extra_face_scale[i]));
    }
    for (VertexId v : extra_triangles[i]) {
      if (v >= total_vertices) {
        return absl::InvalidArgumentError(
            absl::StrFormat("extra face %d references vertex %d, but the extended mesh has %d "
                            "vertices",
                            i, v, total_vertices));
      }
      if (v < nv && !mesh.is_boundary_vertex(v)) {
        return absl::InvalidArgumentError(absl::StrFormat(
            "extra face %d uses vertex %d, which is not on the mesh's boundary", i, v));
      }
    }
  }
  ExtendedMesh ext;
  ext.mesh_ = &mesh;
  ext.base_vertices_ = nv;
  ext.base_faces_ = nf;
  for (const Triangle& t : extra_triangles) {
    for (VertexId v : t) {
      if (v < nv) ext.joined_vertices_.push_back(v);
    }
  }
  std::sort(ext.joined_vertices_.begin(), ext.joined_vertices_.end());
  ext.joined_vertices_.erase(std::unique(ext.joined_vertices_.begin(), ext.joined_vertices_.end()),
                             ext.joined_vertices_.end());
  const std::size_t joined = ext.joined_vertices_.size();
  ext.extra_positions_ = std::move(extra_positions);
  ext.extra_triangles_ = std::move(extra_triangles);
  ext.extra_face_scale_ = std::move(extra_face_scale);

  // The extra faces on their own (the joined mesh vertices first, then the extra ones):
  // TriangleMesh::Create checks each face, and their edges and fans among themselves.
  auto slot_of = [&](VertexId v) {
    return static_cast<VertexId>(v < nv ? ext.JoinedIndex(v) : joined + (v - nv));
  };
  std::vector<Vec3> patch_positions;
  patch_positions.reserve(joined + ext.extra_positions_.size());
  for (VertexId v : ext.joined_vertices_) patch_positions.push_back(mesh.position(v));
  patch_positions.insert(patch_positions.end(), ext.extra_positions_.begin(),
                         ext.extra_positions_.end());
  std::vector<Triangle> patch_triangles;
  patch_triangles.reserve(ext.extra_triangles_.size());
  for (const Triangle& t : ext.extra_triangles_) {
    patch_triangles.push_back({slot_of(t[0]), slot_of(t[1]), slot_of(t[2])});
  }
  const bool has_faces = !ext.extra_triangles_.empty();
  absl::StatusOr<TriangleMesh> patch = absl::InvalidArgumentError("no extra faces");
  if (has_faces) {
    patch = TriangleMesh::Create(std::move(patch_positions), std::move(patch_triangles));
  } else {
    // Nothing joins the mesh: the extra vertices, if any, are isolated (and only their
    // coordinates can be wrong).
    for (std::size_t i = 0; i < ext.extra_positions_.size(); ++i) {
      const Vec3& p = ext.extra_positions_[i];
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z) ||
          std::max({std::abs(p.x), std::abs(p.y), std::abs(p.z)}) > kMaxCoordinateMagnitude) {
        return absl::InvalidArgumentError(
            absl::StrFormat("extra vertex %d has a non-finite or too large coordinate (%g, %g, %g)",
                            i, p.x, p.y, p.z));
      }
    }
  }
  if (has_faces && !patch.ok()) {
    return absl::InvalidArgumentError(
        absl::StrCat("the extra faces are not a valid mesh: ", patch.status().message()));
  }

  // Edge lengths, and the opposite half-edges: within the extra faces as they pair among
  // themselves; along an edge of two mesh vertices, the mesh's boundary half-edge there.
  const std::size_t extra_faces = ext.extra_triangles_.size();
  ext.extra_edge_lengths_.resize(3 * extra_faces);
  ext.extra_opposite_.assign(3 * extra_faces, kInvalidIndex);
  for (std::size_t i = 0; i < extra_faces; ++i) {
    const Triangle& t = ext.extra_triangles_[i];
    for (int k = 0; k < 3; ++k) {
      const VertexId a = t[k], b = t[(k + 1) % 3];
      ext.extra_edge_lengths_[3 * i + k] =
          Distance(ext.position(a), ext.position(b)) * ext.extra_face_scale_[i];
      const HalfedgeId own = static_cast<HalfedgeId>(3 * (nf + i) + k);
      const HalfedgeId paired = patch->opposite(static_cast<HalfedgeId>(3 * i + k));
      HalfedgeId in_mesh = kInvalidIndex;
      if (a < nv && b < nv) {
        for (HalfedgeId corner : mesh.vertex_corners(a)) {
          in_mesh = unfolding::HalfedgeInFace(mesh, TriangleMesh::face_of(corner), a, b);
          if (in_mesh != kInvalidIndex) break;
        }
      }
      if (in_mesh != kInvalidIndex &&
          (paired != kInvalidIndex || mesh.opposite(in_mesh) != kInvalidIndex)) {
        return absl::InvalidArgumentError(absl::StrFormat(
            "edge (%d, %d) of extra face %d is non-manifold: the mesh and the extra faces share "
            "it with more than two faces",
            a, b, i));
      }
      if (paired != kInvalidIndex) {
        ext.extra_opposite_[3 * i + k] =
            static_cast<HalfedgeId>(3 * (nf + TriangleMesh::face_of(paired)) + paired % 3);
      } else if (in_mesh != kInvalidIndex) {
        ext.extra_opposite_[3 * i + k] = in_mesh;
        ext.joined_opposite_.push_back({in_mesh, own});
      }
    }
    // A face of three mesh vertices must not repeat a mesh face.
    if (t[0] < nv && t[1] < nv && t[2] < nv) {
      Triangle sorted = t;
      std::sort(sorted.begin(), sorted.end());
      for (HalfedgeId corner : mesh.vertex_corners(t[0])) {
        Triangle other = mesh.triangle(TriangleMesh::face_of(corner));
        std::sort(other.begin(), other.end());
        if (other == sorted) {
          return absl::InvalidArgumentError(absl::StrFormat("extra face %d duplicates face %d", i,
                                                            TriangleMesh::face_of(corner)));
        }
      }
    }
  }
  std::sort(ext.joined_opposite_.begin(), ext.joined_opposite_.end());

  // Corner lists: a joined vertex's mesh corners, then its extra ones; an extra vertex's.
  const std::size_t slots = joined + ext.extra_positions_.size();
  ext.corner_offsets_.assign(slots + 1, 0);
  for (std::size_t s = 0; s < joined; ++s) {
    ext.corner_offsets_[s + 1] =
        static_cast<std::uint32_t>(mesh.vertex_corners(ext.joined_vertices_[s]).size());
  }
  for (const Triangle& t : ext.extra_triangles_) {
    for (VertexId v : t) ++ext.corner_offsets_[slot_of(v) + 1];
  }
  for (std::size_t s = 0; s < slots; ++s) ext.corner_offsets_[s + 1] += ext.corner_offsets_[s];
  ext.corner_list_.resize(ext.corner_offsets_.back());
  {
    std::vector<std::uint32_t> fill(ext.corner_offsets_.begin(), ext.corner_offsets_.end() - 1);
    for (std::size_t s = 0; s < joined; ++s) {
      for (HalfedgeId c : mesh.vertex_corners(ext.joined_vertices_[s]))
        ext.corner_list_[fill[s]++] = c;
    }
    for (std::size_t i = 0; i < extra_faces; ++i) {
      for (int k = 0; k < 3; ++k) {
        ext.corner_list_[fill[slot_of(ext.extra_triangles_[i][k])]++] =
            static_cast<HalfedgeId>(3 * (nf + i) + k);
      }
    }
  }

  // At a joined vertex the mesh's faces and the extra ones must form one fan.
  std::vector<FaceId> reached;
  std::vector<HalfedgeId> stack;
  for (std::size_t s = 0; s < joined; ++s) {
    const VertexId v = ext.joined_vertices_[s];
    const std::span<const HalfedgeId> corners = ext.OwnCorners(s);
    reached.assign(1, TriangleMesh::face_of(corners[0]));
    stack.assign(1, corners[0]);
    while (!stack.empty()) {
      const HalfedgeId c = stack.back();
      stack.pop_back();
      const FaceId f = TriangleMesh::face_of(c);
      for (HalfedgeId e : {c, 3 * f + (c % 3 + 2) % 3}) {
        const HalfedgeId o = ext.opposite(e);
        if (o == kInvalidIndex) continue;
        const FaceId g = TriangleMesh::face_of(o);
        if (std::find(reached.begin(), reached.end(), g) != reached.end()) continue;
        reached.push_back(g);
        const Triangle& u = ext.triangle(g);
        stack.push_back(3 * g + (u[0] == v ? 0 : (u[1] == v ? 1 : 2)));
      }
    }
    if (reached.size() != corners.size()) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "vertex %d is non-manifold: its faces and the extra ones form more than one fan", v));
    }
  }

  // The boundary left: the mesh's boundary half-edges no extra face covers, and the extra
  // faces' own.
  for (HalfedgeId h = 0; h < 3 * nf; ++h)
    ext.boundary_halfedges_ += mesh.opposite(h) == kInvalidIndex;
  ext.boundary_halfedges_ -= ext.joined_opposite_.size();
  for (std::size_t i = 0; i < 3 * extra_faces; ++i) {
    ext.boundary_halfedges_ += ext.extra_opposite_[i] == kInvalidIndex;
  }
  return ext;
}

std::size_t ExtendedMesh::JoinedIndex(VertexId v) const {
  const auto it = std::lower_bound(joined_vertices_.begin(), joined_vertices_.end(), v);
  if (it == joined_vertices_.end() || *it != v) return kInvalidIndex;
  return static_cast<std::size_t>(it - joined_vertices_.begin());
}

HalfedgeId ExtendedMesh::opposite(HalfedgeId h) const {
  if (h >= 3 * base_faces_) return extra_opposite_[h - 3 * base_faces_];
  const HalfedgeId o = mesh_->opposite(h);
  if (o != kInvalidIndex) return o;
  const auto it = std::lower_bound(joined_opposite_.begin(), joined_opposite_.end(),
                                   std::pair{h, HalfedgeId{0}});
  return it != joined_opposite_.end() && it->first == h ? it->second : kInvalidIndex;
}

absl::StatusOr<TriangleMesh> ExtendedMesh::ToMesh() const {
  std::vector<Vec3> positions(mesh_->positions().begin(), mesh_->positions().end());
  positions.insert(positions.end(), extra_positions_.begin(), extra_positions_.end());
  std::vector<Triangle> triangles(mesh_->triangles().begin(), mesh_->triangles().end());
  triangles.insert(triangles.end(), extra_triangles_.begin(), extra_triangles_.end());
  std::vector<double> scale(base_faces_, 1.0);
  scale.insert(scale.end(), extra_face_scale_.begin(), extra_face_scale_.end());
  absl::StatusOr<TriangleMesh> whole =
      TriangleMesh::Create(std::move(positions), std::move(triangles));
  if (!whole.ok()) return whole.status();
  return TriangleMesh::WithScaledFaceMetric(*std::move(whole), scale);
}

std::size_t ExtendedMesh::memory_bytes() const {
  return sizeof(*this) + extra_positions_.capacity() * sizeof(Vec3) +
         extra_triangles_.capacity() * sizeof(Triangle) +
         (extra_face_scale_.capacity() + extra_edge_lengths_.capacity()) * sizeof(double) +
         extra_opposite_.capacity() * sizeof(HalfedgeId) +
         joined_opposite_.capacity() * sizeof(joined_opposite_[0]) +
         joined_vertices_.capacity() * sizeof(VertexId) +
         corner_offsets_.capacity() * sizeof(std::uint32_t) +
         corner_list_.capacity() * sizeof(HalfedgeId);
}

ExtendedStencils::ExtendedStencils(const ExtendedMesh& mesh, const MarchingStencils& base)
    : base_(&base),
      base_vertices_(mesh.base().num_vertices()),
      base_count_(static_cast<std::uint32_t>(base.num_virtual_stencils())) {
  // Where a stencil stands in the extension's MarchingStencils, which lists them corner by
  // corner: a mesh stencil at its index (tie 1); a new one of mesh corner h before the mesh
  // stencils of the corners after h, i.e. at twice the split corners before h (tie 0); the extra
  // faces' after every mesh corner's. Then by corner and by which of the corner's two it is.
  using Key = std::tuple<std::uint64_t, int, HalfedgeId, int>;
  struct Added {
    Key key;
    std::uint32_t index;
  };
  std::vector<Added> added;
  auto add = [&](const unfolding::CornerUnfolding& corner, std::uint64_t position, HalfedgeId h) {
    for (int j = 0; j < 2; ++j) {
      added.push_back(
          {Key{position, 0, h, j}, base_count_ + static_cast<std::uint32_t>(own_.size())});
      own_.push_back(corner.stencils[j]);
    }
  };
  std::uint64_t split_before = 0;
  HalfedgeId scanned = 0;
  for (HalfedgeId h : base.corners_reaching_boundary()) {
    for (; scanned < h; ++scanned) split_before += base.corner_is_split(scanned) ? 1 : 0;
    const unfolding::CornerUnfolding corner =
        unfolding::UnfoldCorner(mesh, TriangleMesh::face_of(h), static_cast<int>(h % 3));
    if (corner.split) add(corner, 2 * split_before, h);
  }
  for (FaceId f = static_cast<FaceId>(mesh.base().num_faces()); f < mesh.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const unfolding::CornerUnfolding corner = unfolding::UnfoldCorner(mesh, f, k);
      if (corner.split) add(corner, base_count_, 3 * f + k);
    }
  }

  // The vertices whose lists change: the known vertices of the new stencils, and every extra
  // vertex (with an empty list when it has none).
  for (const VirtualStencil& s : own_) {
    for (VertexId v : {s.p, s.q}) {
      if (v < base_vertices_) own_vertices_.push_back(v);
    }
  }
  std::sort(own_vertices_.begin(), own_vertices_.end());
  own_vertices_.erase(std::unique(own_vertices_.begin(), own_vertices_.end()), own_vertices_.end());
  has_own_list_.assign(base_vertices_, false);
  for (VertexId v : own_vertices_) has_own_list_[v] = true;
  const std::size_t slots = own_vertices_.size() + (mesh.num_vertices() - base_vertices_);
  std::vector<std::vector<Added>> lists(slots);
  for (std::size_t s = 0; s < own_vertices_.size(); ++s) {
    for (std::uint32_t i : base.virtual_stencils_of(own_vertices_[s])) {
      lists[s].push_back({Key{i, 1, 0, 0}, i});
    }
  }
  for (const Added& a : added) {
    const VirtualStencil& s = own_[a.index - base_count_];
    lists[OwnSlot(s.p)].push_back(a);
    lists[OwnSlot(s.q)].push_back(a);
  }
  by_vertex_offsets_.assign(slots + 1, 0);
  for (std::size_t s = 0; s < slots; ++s) {
    std::sort(lists[s].begin(), lists[s].end(),
              [](const Added& a, const Added& b) { return a.key < b.key; });
    by_vertex_offsets_[s + 1] = by_vertex_offsets_[s] + static_cast<std::uint32_t>(lists[s].size());
    for (const Added& a : lists[s]) by_vertex_.push_back(a.index);
  }
}

std::size_t ExtendedStencils::OwnSlot(VertexId v) const {
  if (v >= base_vertices_) return own_vertices_.size() + (v - base_vertices_);
  return static_cast<std::size_t>(std::lower_bound(own_vertices_.begin(), own_vertices_.end(), v) -
                                  own_vertices_.begin());
}

std::size_t ExtendedStencils::memory_bytes() const {
  return sizeof(*this) + own_.capacity() * sizeof(VirtualStencil) + has_own_list_.capacity() / 8 +
         own_vertices_.capacity() * sizeof(VertexId) +
         (by_vertex_offsets_.capacity() + by_vertex_.capacity()) * sizeof(std::uint32_t);
}

}  // namespace geodesic
