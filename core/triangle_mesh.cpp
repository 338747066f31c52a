#include "core/triangle_mesh.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "absl/strings/str_format.h"
#include "core/parallel_for.h"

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

// Meshes with fewer faces are checked and built on the calling thread alone.
constexpr std::size_t kFacesWorthAThread = 100000;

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
  Vec3 e0 = positions[t[1]] - positions[t[0]];
  Vec3 e1 = positions[t[2]] - positions[t[0]];
  Vec3 e2 = positions[t[2]] - positions[t[1]];
  if (e0 == Vec3{} || e1 == Vec3{} || e2 == Vec3{}) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "face %d (%d, %d, %d) has zero area (its vertices are collinear or coincide)", f, t[0],
        t[1], t[2]));
  }
  const double shortest_squared = std::min({Dot(e0, e0), Dot(e1, e1), Dot(e2, e2)});
  if (!(shortest_squared >= kMinEdgeLength * kMinEdgeLength)) {
    const double shortest = std::sqrt(shortest_squared);
    return absl::InvalidArgumentError(absl::StrFormat(
        "face %d (%d, %d, %d) has an edge of length %g, too short: edges must be at least %g "
        "long, or their squares lose precision (scale the mesh up)",
        f, t[0], t[1], t[2], shortest, kMinEdgeLength));
  }
  // The collinearity test is a ratio, so it must not depend on the face's scale: the edges are
  // brought to unit size by a power of two (exact) first. With coordinates near the limits, the
  // squares below would otherwise underflow to 0 (a tiny face called "collinear") or overflow.
  const double largest_component =
      std::max({std::abs(e0.x), std::abs(e0.y), std::abs(e0.z), std::abs(e1.x), std::abs(e1.y),
                std::abs(e1.z), std::abs(e2.x), std::abs(e2.y), std::abs(e2.z)});
  if (largest_component < 0x1p-100 || largest_component > 0x1p100) {
    const double unit = std::ldexp(1.0, -std::ilogb(largest_component));
    e0 = unit * e0;
    e1 = unit * e1;
    e2 = unit * e2;
  }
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

// Faces with the same three vertices, in any order. The faces are grouped by their smallest
// vertex (a counting sort) and each group sorted by the other two: linear in the face count, with
// no hash table (which, at a million faces, was most of the cost of creating a mesh). Reports the
// same pair a scan in face order would meet first: the lowest face that repeats an earlier one.
absl::Status CheckDuplicateFaces(std::span<const Triangle> triangles, std::size_t num_vertices) {
  struct Key {
    VertexId middle, largest;
    FaceId face;
    bool operator<(const Key& o) const {
      if (middle != o.middle) return middle < o.middle;
      if (largest != o.largest) return largest < o.largest;
      return face < o.face;
    }
  };
  std::vector<std::uint32_t> offsets(num_vertices + 1, 0);
  for (const Triangle& t : triangles) ++offsets[std::min({t[0], t[1], t[2]}) + 1];
  for (std::size_t v = 0; v < num_vertices; ++v) offsets[v + 1] += offsets[v];
  std::vector<Key> keys(triangles.size());
  {
    std::vector<std::uint32_t> fill(offsets.begin(), offsets.end() - 1);
    for (FaceId f = 0; f < triangles.size(); ++f) {
      Triangle sorted = triangles[f];
      std::sort(sorted.begin(), sorted.end());
      keys[fill[sorted[0]]++] = {sorted[1], sorted[2], f};
    }
  }
  FaceId repeat = kInvalidIndex, original = kInvalidIndex;
  for (std::size_t v = 0; v < num_vertices; ++v) {
    const auto group_end = keys.begin() + offsets[v + 1];
    std::sort(keys.begin() + offsets[v], group_end);
    // Each run of equal vertices lists its faces in increasing order: a scan in face order
    // would stop at the run's second face.
    for (auto run = keys.begin() + offsets[v]; run != group_end;) {
      auto next = run + 1;
      while (next != group_end && next->middle == run->middle && next->largest == run->largest) {
        ++next;
      }
      if (next - run >= 2 && run[1].face < repeat) {
        repeat = run[1].face;
        original = run[0].face;
      }
      run = next;
    }
  }
  if (repeat == kInvalidIndex) return absl::OkStatus();
  return absl::InvalidArgumentError(
      absl::StrFormat("face %d (%d, %d, %d) duplicates face %d", repeat, triangles[repeat][0],
                      triangles[repeat][1], triangles[repeat][2], original));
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
    const Vec3& p = positions[v];
    if (!IsFinite(p)) {
      return absl::InvalidArgumentError(
          absl::StrFormat("vertex %d has a non-finite coordinate (%g, %g, %g)", v, p.x, p.y, p.z));
    }
    if (std::max({std::abs(p.x), std::abs(p.y), std::abs(p.z)}) > kMaxCoordinateMagnitude) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "vertex %d has coordinates too large: (%g, %g, %g) exceed +-%g, where squared lengths "
          "and areas overflow (scale the mesh down)",
          v, p.x, p.y, p.z, kMaxCoordinateMagnitude));
    }
  }
  for (FaceId f = 0; f < triangles.size(); ++f) {
    if (absl::Status s = ValidateFace(f, triangles[f], positions); !s.ok()) return s;
  }

  TriangleMesh mesh;
  mesh.positions_ = std::move(positions);
  mesh.triangles_ = std::move(triangles);
  const std::size_t nv = mesh.positions_.size();
  const std::size_t nf = mesh.triangles_.size();
  std::size_t boundary_halfedges = 0;

  // The mesh's tables, checking on the way that every edge and vertex is manifold.
  auto build_tables = [&]() -> absl::Status {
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

    // Edge lengths.
    mesh.edge_lengths_.resize(3 * nf);
    for (FaceId f = 0; f < nf; ++f) {
      const Triangle& t = mesh.triangles_[f];
      for (int k = 0; k < 3; ++k) {
        mesh.edge_lengths_[3 * f + k] =
            Distance(mesh.positions_[t[k]], mesh.positions_[t[(k + 1) % 3]]);
      }
    }

    // Opposite half-edges. Every edge (a, b) with a < b is paired at vertex a, among the
    // half-edges around a sorted by their other end: O(degree log degree) per vertex, so a vertex
    // of huge degree (a cone apex, a hostile file) costs no more than its share.
    mesh.opposite_.assign(3 * nf, kInvalidIndex);
    struct Incident {
      VertexId other;
      HalfedgeId halfedge;
      bool operator<(const Incident& o) const {
        return other != o.other ? other < o.other : halfedge < o.halfedge;
      }
    };
    std::vector<Incident> around;
    for (VertexId a = 0; a < nv; ++a) {
      around.clear();
      for (HalfedgeId c : mesh.vertex_corners(a)) {
        const FaceId f = face_of(c);
        const int k = static_cast<int>(c % 3);
        const Triangle& t = mesh.triangles_[f];
        // Half-edge c runs a -> next; half-edge 3f + (k + 2) runs prev -> a.
        if (t[(k + 1) % 3] > a) around.push_back({t[(k + 1) % 3], c});
        if (t[(k + 2) % 3] > a) around.push_back({t[(k + 2) % 3], 3 * f + (k + 2) % 3});
      }
      std::sort(around.begin(), around.end());
      for (std::size_t i = 0; i < around.size();) {
        std::size_t j = i + 1;
        while (j < around.size() && around[j].other == around[i].other) ++j;
        if (j - i > 2) {
          return absl::InvalidArgumentError(absl::StrFormat(
              "edge (%d, %d) is non-manifold: it is shared by %d faces (faces %d, %d, %d among "
              "them)",
              a, around[i].other, j - i, face_of(around[i].halfedge),
              face_of(around[i + 1].halfedge), face_of(around[i + 2].halfedge)));
        }
        if (j - i == 2) {
          mesh.opposite_[around[i].halfedge] = around[i + 1].halfedge;
          mesh.opposite_[around[i + 1].halfedge] = around[i].halfedge;
        } else {
          ++boundary_halfedges;
        }
        i = j;
      }
    }
    mesh.num_edges_ = (3 * nf + boundary_halfedges) / 2;

    // Non-manifold vertices: the faces around a vertex must form a single fan, i.e. be connected
    // through the edges incident to the vertex. `visited_by[f] == v + 1` marks faces reached from
    // v.
    mesh.boundary_vertex_.assign(nv, 0);
    std::vector<VertexId> visited_by(nf, 0);
    std::vector<HalfedgeId> stack;
    for (VertexId v = 0; v < nv; ++v) {
      const auto corners = mesh.vertex_corners(v);
      if (corners.empty()) continue;
      stack.assign(1, corners[0]);
      visited_by[face_of(corners[0])] = v + 1;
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
          if (visited_by[g] == v + 1) continue;
          visited_by[g] = v + 1;
          ++count;
          const Triangle& u = mesh.triangles_[g];
          stack.push_back(3 * g + (u[0] == v ? 0 : (u[1] == v ? 1 : 2)));
        }
      }
      if (count != corners.size()) {
        return absl::InvalidArgumentError(absl::StrFormat(
            "vertex %d is non-manifold: its %d faces form more than one fan", v, corners.size()));
      }
    }
    return absl::OkStatus();
  };

  // The duplicate check only reads the faces and the tables only build, so on a large mesh they
  // run side by side (on a 1M-vertex mesh each is about half of creating it); a small one is not
  // worth a thread.
  absl::Status duplicates, tables;
  const absl::Status ran = ParallelFor(2, nf >= kFacesWorthAThread ? 2 : 1, [&](std::size_t part) {
    if (part == 0) {
      duplicates = CheckDuplicateFaces(mesh.triangles_, nv);
    } else {
      tables = build_tables();
    }
    return absl::OkStatus();
  });
  (void)ran;  // the parts report through their own statuses
  // The errors in the order a check one after the other meets them: a repeated face first.
  if (!duplicates.ok()) return duplicates;
  if (!tables.ok()) return tables;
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

absl::StatusOr<TriangleMesh> TriangleMesh::WithScaledFaceMetric(
    TriangleMesh mesh, std::span<const double> face_scale) {
  if (face_scale.size() != mesh.num_faces()) {
    return absl::InvalidArgumentError(absl::StrFormat("%d face scales for a mesh of %d faces",
                                                      face_scale.size(), mesh.num_faces()));
  }
  for (std::size_t f = 0; f < face_scale.size(); ++f) {
    if (!(face_scale[f] > 0) || !std::isfinite(face_scale[f])) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "face %d has scale %g; scales must be finite and positive", f, face_scale[f]));
    }
    for (int k = 0; k < 3; ++k) mesh.edge_lengths_[3 * f + k] *= face_scale[f];
  }
  return mesh;
}

}  // namespace geodesic
