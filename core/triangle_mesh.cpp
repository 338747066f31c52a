#include "core/triangle_mesh.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "absl/strings/str_format.h"

namespace geodesic {

double Dot(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
Vec3 Cross(const Vec3& a, const Vec3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
double Norm(const Vec3& a) { return std::sqrt(Dot(a, a)); }
double Distance(const Vec3& a, const Vec3& b) { return Norm(a - b); }

namespace {

bool IsFinite(const Vec3& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
}

// Checks everything that can be told from one face alone.
absl::Status ValidateFace(FaceId f, const Triangle& t, std::span<const Vec3> positions) {
  for (VertexId v : t) {
    if (v >= positions.size()) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "face %d references vertex %d, but the mesh has %d vertices", f, v, positions.size()));
    }
  }
  if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) {
    return absl::InvalidArgumentError(
        absl::StrFormat("face %d (%d, %d, %d) repeats a vertex", f, t[0], t[1], t[2]));
  }
  const Vec3 e0 = positions[t[1]] - positions[t[0]];
  const Vec3 e1 = positions[t[2]] - positions[t[0]];
  const Vec3 e2 = positions[t[2]] - positions[t[1]];
  const double longest_squared = std::max({Dot(e0, e0), Dot(e1, e1), Dot(e2, e2)});
  // Twice the area relative to the squared longest edge is the sine of the largest angle's
  // supplement scale; 1e-12 only flags faces that are collinear up to round-off, never
  // legitimate needles (a 0.1 degree sliver is at ~1e-3).
  if (!(Norm(Cross(e0, e1)) > 1e-12 * longest_squared)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "face %d (%d, %d, %d) has zero area (its vertices are collinear or coincide)", f, t[0],
        t[1], t[2]));
  }
  return absl::OkStatus();
}

absl::Status CheckDuplicateFaces(std::span<const Triangle> triangles) {
  struct KeyHash {
    std::size_t operator()(const Triangle& t) const {
      return (static_cast<std::size_t>(t[0]) * 0x9E3779B97F4A7C15ull) ^
             (static_cast<std::size_t>(t[1]) * 0xC2B2AE3D27D4EB4Full) ^ t[2];
    }
  };
  std::unordered_map<Triangle, FaceId, KeyHash> first_face;
  first_face.reserve(triangles.size());
  for (FaceId f = 0; f < triangles.size(); ++f) {
    Triangle key = triangles[f];
    std::sort(key.begin(), key.end());
    auto [it, inserted] = first_face.emplace(key, f);
    if (!inserted) {
      return absl::InvalidArgumentError(absl::StrFormat("face %d (%d, %d, %d) duplicates face %d",
                                                        f, triangles[f][0], triangles[f][1],
                                                        triangles[f][2], it->second));
    }
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<TriangleMesh> TriangleMesh::Create(std::vector<Vec3> positions,
                                                  std::vector<Triangle> triangles) {
  if (positions.empty()) return absl::InvalidArgumentError("mesh has no vertices");
  if (triangles.empty()) return absl::InvalidArgumentError("mesh has no faces");
  if (positions.size() >= kInvalidIndex || triangles.size() >= kInvalidIndex / 3) {
    return absl::InvalidArgumentError("mesh is too large for 32-bit indices");
  }
  for (VertexId v = 0; v < positions.size(); ++v) {
    if (!IsFinite(positions[v])) {
      return absl::InvalidArgumentError(
          absl::StrFormat("vertex %d has a non-finite coordinate (%g, %g, %g)", v, positions[v].x,
                          positions[v].y, positions[v].z));
    }
  }
  for (FaceId f = 0; f < triangles.size(); ++f) {
    if (absl::Status s = ValidateFace(f, triangles[f], positions); !s.ok()) return s;
  }
  if (absl::Status s = CheckDuplicateFaces(triangles); !s.ok()) return s;

  TriangleMesh mesh;
  mesh.positions_ = std::move(positions);
  mesh.triangles_ = std::move(triangles);
  const std::size_t nv = mesh.positions_.size();
  const std::size_t nf = mesh.triangles_.size();

  // Vertex -> corners, as a counting sort (CSR).
  mesh.corner_offsets_.assign(nv + 1, 0);
  for (const Triangle& t : mesh.triangles_) {
    for (VertexId v : t) ++mesh.corner_offsets_[v + 1];
  }
  for (std::size_t v = 0; v < nv; ++v) mesh.corner_offsets_[v + 1] += mesh.corner_offsets_[v];
  mesh.corner_list_.resize(3 * nf);
  {
    std::vector<std::uint32_t> fill(mesh.corner_offsets_.begin(), mesh.corner_offsets_.end() - 1);
    for (FaceId f = 0; f < nf; ++f) {
      for (int k = 0; k < 3; ++k) mesh.corner_list_[fill[mesh.triangles_[f][k]]++] = 3 * f + k;
    }
  }

  // Edge lengths and opposite half-edges. The faces sharing edge (a, b) are found among the
  // corners of a, which keeps the search local (vertex degree) instead of a global sort.
  mesh.edge_lengths_.resize(3 * nf);
  mesh.opposite_.assign(3 * nf, kInvalidIndex);
  std::size_t boundary_halfedges = 0;
  for (FaceId f = 0; f < nf; ++f) {
    const Triangle& t = mesh.triangles_[f];
    for (int k = 0; k < 3; ++k) {
      const VertexId a = t[k];
      const VertexId b = t[(k + 1) % 3];
      const HalfedgeId h = 3 * f + k;
      mesh.edge_lengths_[h] = Distance(mesh.positions_[a], mesh.positions_[b]);
      int sharing = 0;
      for (HalfedgeId c : mesh.vertex_corners(a)) {
        const FaceId g = face_of(c);
        if (g == f) continue;
        const Triangle& u = mesh.triangles_[g];
        const int ca = static_cast<int>(c % 3);
        // In face g, the edge (a, b) is either a -> next (consistent orientation) or prev -> a.
        if (u[(ca + 1) % 3] == b) {
          mesh.opposite_[h] = c;
          ++sharing;
        } else if (u[(ca + 2) % 3] == b) {
          mesh.opposite_[h] = 3 * g + (ca + 2) % 3;
          ++sharing;
        }
      }
      if (sharing > 1) {
        return absl::InvalidArgumentError(absl::StrFormat(
            "edge (%d, %d) is non-manifold: it is shared by %d faces (face %d among them)",
            std::min(a, b), std::max(a, b), sharing + 1, f));
      }
      if (sharing == 0) ++boundary_halfedges;
    }
  }
  mesh.num_edges_ = (3 * nf + boundary_halfedges) / 2;

  // Non-manifold vertices: the faces around a vertex must form a single fan, i.e. be connected
  // through the edges incident to the vertex.
  mesh.boundary_vertex_.assign(nv, 0);
  std::vector<std::uint8_t> reached;
  std::vector<HalfedgeId> stack;
  for (VertexId v = 0; v < nv; ++v) {
    const auto corners = mesh.vertex_corners(v);
    if (corners.empty()) continue;
    reached.assign(corners.size(), 0);
    auto index_of = [&](HalfedgeId corner) {
      return static_cast<std::size_t>(std::find(corners.begin(), corners.end(), corner) -
                                      corners.begin());
    };
    stack.assign(1, corners[0]);
    reached[0] = 1;
    std::size_t count = 1;
    while (!stack.empty()) {
      const HalfedgeId c = stack.back();
      stack.pop_back();
      const FaceId f = face_of(c);
      const int k = static_cast<int>(c % 3);
      // The two edges of face f at v: v -> next (half-edge c) and prev -> v.
      for (HalfedgeId e : {c, 3 * f + (k + 2) % 3}) {
        const HalfedgeId o = mesh.opposite_[e];
        if (o == kInvalidIndex) {
          mesh.boundary_vertex_[v] = 1;
          continue;
        }
        const FaceId g = face_of(o);
        const Triangle& u = mesh.triangles_[g];
        const int cv = u[0] == v ? 0 : (u[1] == v ? 1 : 2);
        const std::size_t i = index_of(3 * g + cv);
        if (i < corners.size() && !reached[i]) {
          reached[i] = 1;
          ++count;
          stack.push_back(3 * g + cv);
        }
      }
    }
    if (count != corners.size()) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "vertex %d is non-manifold: its %d faces form more than one fan", v, corners.size()));
    }
  }
  mesh.has_boundary_ = boundary_halfedges > 0;
  return mesh;
}

std::size_t TriangleMesh::memory_bytes() const {
  return sizeof(*this) + positions_.capacity() * sizeof(Vec3) +
         triangles_.capacity() * sizeof(Triangle) + opposite_.capacity() * sizeof(HalfedgeId) +
         edge_lengths_.capacity() * sizeof(double) +
         corner_offsets_.capacity() * sizeof(std::uint32_t) +
         corner_list_.capacity() * sizeof(HalfedgeId) + boundary_vertex_.capacity();
}

}  // namespace geodesic
