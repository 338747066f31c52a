#include "core/boundary_analysis.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <numeric>

namespace geodesic {
namespace {

// Union-find over vertices with path halving; used to count face components.
class DisjointSets {
 public:
  explicit DisjointSets(std::size_t n) : parent_(n) {
    std::iota(parent_.begin(), parent_.end(), 0);
  }
  VertexId Find(VertexId v) {
    while (parent_[v] != v) {
      parent_[v] = parent_[parent_[v]];
      v = parent_[v];
    }
    return v;
  }
  void Union(VertexId a, VertexId b) {
    a = Find(a);
    b = Find(b);
    if (a != b) parent_[std::max(a, b)] = std::min(a, b);
  }

 private:
  std::vector<VertexId> parent_;
};

// Traces the boundary loops. In a validated mesh every boundary vertex lies on exactly two
// boundary edges (its faces form one fan), so the boundary edges form disjoint cycles. They are
// followed as undirected edges because face orientation need not be consistent; each loop
// starts along the direction of its first boundary half-edge, so on a consistently oriented
// mesh the loop runs with the faces' orientation.
std::vector<BoundaryLoop> TraceBoundaryLoops(const TriangleMesh& mesh) {
  const std::size_t nv = mesh.num_vertices();
  std::vector<std::array<VertexId, 2>> neighbours(nv, {kInvalidIndex, kInvalidIndex});
  const std::size_t num_halfedges = 3 * mesh.num_faces();
  for (HalfedgeId h = 0; h < num_halfedges; ++h) {
    if (mesh.opposite(h) != kInvalidIndex) continue;
    const Triangle& t = mesh.triangle(TriangleMesh::face_of(h));
    const VertexId a = t[h % 3], b = t[(h % 3 + 1) % 3];
    for (auto [from, to] : {std::pair{a, b}, std::pair{b, a}}) {
      auto& slots = neighbours[from];
      (slots[0] == kInvalidIndex ? slots[0] : slots[1]) = to;
    }
  }

  std::vector<BoundaryLoop> loops;
  std::vector<std::uint8_t> visited(nv, 0);
  for (HalfedgeId h = 0; h < num_halfedges; ++h) {
    if (mesh.opposite(h) != kInvalidIndex) continue;
    const Triangle& t = mesh.triangle(TriangleMesh::face_of(h));
    const VertexId start = t[h % 3];
    if (visited[start]) continue;
    BoundaryLoop loop;
    VertexId previous = start;
    VertexId current = t[(h % 3 + 1) % 3];
    loop.vertices.push_back(start);
    visited[start] = 1;
    loop.perimeter += Distance(mesh.position(start), mesh.position(current));
    while (current != start && !visited[current]) {
      visited[current] = 1;
      loop.vertices.push_back(current);
      const auto& slots = neighbours[current];
      const VertexId next = slots[0] != previous ? slots[0] : slots[1];
      if (next == kInvalidIndex) break;  // unreachable for a validated mesh
      loop.perimeter += Distance(mesh.position(current), mesh.position(next));
      previous = current;
      current = next;
    }
    loops.push_back(std::move(loop));
  }
  std::stable_sort(loops.begin(), loops.end(), [](const BoundaryLoop& a, const BoundaryLoop& b) {
    return a.perimeter > b.perimeter;
  });
  return loops;
}

// Connected components of faces (across shared edges), and whether each can be oriented
// consistently. A breadth-first search gives every face a flip bit so that each interior edge is
// traversed in opposite directions by its two faces; an edge whose faces would need it both ways
// proves the component non-orientable.
struct FaceComponents {
  std::vector<std::uint32_t> component_of_face;
  std::vector<std::uint8_t> orientable;  // per component
};

FaceComponents OrientFaces(const TriangleMesh& mesh) {
  const std::size_t nf = mesh.num_faces();
  FaceComponents result;
  result.component_of_face.assign(nf, kInvalidIndex);
  std::vector<std::uint8_t> flipped(nf, 0);
  std::vector<FaceId> queue;
  for (FaceId seed = 0; seed < nf; ++seed) {
    if (result.component_of_face[seed] != kInvalidIndex) continue;
    const auto component = static_cast<std::uint32_t>(result.orientable.size());
    result.orientable.push_back(1);
    result.component_of_face[seed] = component;
    queue.assign(1, seed);
    for (std::size_t next = 0; next < queue.size(); ++next) {
      const FaceId f = queue[next];
      for (int k = 0; k < 3; ++k) {
        const HalfedgeId o = mesh.opposite(TriangleMesh::halfedge(f, k));
        if (o == kInvalidIndex) continue;
        const FaceId g = TriangleMesh::face_of(o);
        // As listed, the faces run along their shared edge in the same direction when both
        // start it at the same vertex; then exactly one of them must be flipped.
        const bool same_direction = mesh.triangle(f)[k] == mesh.triangle(g)[o % 3];
        const std::uint8_t wanted = flipped[f] ^ (same_direction ? 1 : 0);
        if (result.component_of_face[g] == kInvalidIndex) {
          result.component_of_face[g] = component;
          flipped[g] = wanted;
          queue.push_back(g);
        } else if (flipped[g] != wanted) {
          result.orientable[component] = 0;
        }
      }
    }
  }
  return result;
}

}  // namespace

MeshAnalysis AnalyzeMesh(const TriangleMesh& mesh) {
  MeshAnalysis result;
  const std::size_t nv = mesh.num_vertices();
  result.num_vertices = nv;
  result.num_faces = mesh.num_faces();
  result.num_edges = mesh.num_edges();

  DisjointSets sets(nv);
  std::vector<std::uint8_t> referenced(nv, 0);
  for (const Triangle& t : mesh.triangles()) {
    sets.Union(t[0], t[1]);
    sets.Union(t[1], t[2]);
    for (VertexId v : t) referenced[v] = 1;
    const Vec3& a = mesh.position(t[0]);
    result.total_area += 0.5 * Norm(Cross(mesh.position(t[1]) - a, mesh.position(t[2]) - a));
  }
  std::size_t num_referenced = 0;
  for (VertexId v = 0; v < nv; ++v) {
    if (!referenced[v]) continue;
    ++num_referenced;
    if (sets.Find(v) == v) ++result.num_components;
  }
  result.num_isolated_vertices = nv - num_referenced;

  result.boundary_loops = TraceBoundaryLoops(mesh);
  result.boundary_loop_of_vertex.assign(nv, -1);
  for (std::size_t i = 0; i < result.boundary_loops.size(); ++i) {
    for (VertexId v : result.boundary_loops[i].vertices) {
      result.boundary_loop_of_vertex[v] = static_cast<int>(i);
    }
  }
  result.euler_characteristic = static_cast<long long>(num_referenced) -
                                static_cast<long long>(result.num_edges) +
                                static_cast<long long>(result.num_faces);

  // Per component: chi = V - E + F and its boundary loops; then chi = 2 - 2g - b for an
  // orientable component and chi = 2 - k - b (k cross-caps) for a non-orientable one.
  const FaceComponents components = OrientFaces(mesh);
  const std::size_t nc = components.orientable.size();
  std::vector<long long> chi(nc, 0), loops(nc, 0);
  std::vector<std::uint32_t> component_of_vertex(nv, kInvalidIndex);
  for (FaceId f = 0; f < mesh.num_faces(); ++f) {
    const std::uint32_t c = components.component_of_face[f];
    ++chi[c];  // the face
    for (int k = 0; k < 3; ++k) {
      const HalfedgeId h = TriangleMesh::halfedge(f, k);
      const HalfedgeId o = mesh.opposite(h);
      if (o == kInvalidIndex || h < o) --chi[c];  // each edge once
      const VertexId v = mesh.triangle(f)[k];
      if (component_of_vertex[v] == kInvalidIndex) {
        component_of_vertex[v] = c;
        ++chi[c];  // the vertex (a manifold vertex belongs to one component)
      }
    }
  }
  for (const BoundaryLoop& loop : result.boundary_loops) {
    ++loops[component_of_vertex[loop.vertices.front()]];
  }
  result.orientable = true;
  for (std::size_t c = 0; c < nc; ++c) {
    const long long handles = 2 - loops[c] - chi[c];  // 2g, or k
    if (components.orientable[c]) {
      result.genus += handles / 2;
    } else {
      result.orientable = false;
      result.nonorientable_genus += handles;
    }
  }
  result.watertight = !mesh.has_boundary() && result.orientable;

  if (nv > 0) {
    result.bounding_box.min = result.bounding_box.max = mesh.position(0);
    for (const Vec3& p : mesh.positions()) {
      Vec3& lo = result.bounding_box.min;
      Vec3& hi = result.bounding_box.max;
      lo = {std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z)};
      hi = {std::max(hi.x, p.x), std::max(hi.y, p.y), std::max(hi.z, p.z)};
    }
  }

  // Each edge once: a boundary half-edge, or the lower-numbered half-edge of an interior pair.
  double edge_length_sum = 0;
  for (HalfedgeId h = 0; h < 3 * mesh.num_faces(); ++h) {
    const HalfedgeId o = mesh.opposite(h);
    if (o == kInvalidIndex || h < o) edge_length_sum += mesh.edge_length(h);
  }
  if (result.num_edges > 0) {
    result.mean_edge_length = edge_length_sum / static_cast<double>(result.num_edges);
  }
  return result;
}

namespace {
// Interior angle of face f at corner k, from its edge lengths.
double CornerAngle(const TriangleMesh& mesh, FaceId f, int k) {
  const double a = mesh.edge_length(3 * f + k);            // corner k -> k + 1
  const double b = mesh.edge_length(3 * f + (k + 2) % 3);  // corner k + 2 -> k
  const double c = mesh.edge_length(3 * f + (k + 1) % 3);  // opposite
  return std::acos(std::clamp((a * a + b * b - c * c) / (2 * a * b), -1.0, 1.0));
}
}  // namespace

std::vector<double> RimTurningAngles(const TriangleMesh& mesh, const std::vector<VertexId>& rim) {
  std::vector<double> turning;
  turning.reserve(rim.size());
  for (VertexId v : rim) {
    double angle_sum = 0;
    for (HalfedgeId corner : mesh.vertex_corners(v)) {
      angle_sum += CornerAngle(mesh, TriangleMesh::face_of(corner), static_cast<int>(corner % 3));
    }
    // The hole's interior angle at v is 2 pi - angle_sum, so the rim turns by angle_sum - pi.
    turning.push_back(angle_sum - std::numbers::pi);
  }
  return turning;
}

bool BoundsDiskLikeHole(double total_turning) {
  constexpr double kMinTotalTurning = 0.5 * std::numbers::pi;
  return total_turning >= kMinTotalTurning &&
         total_turning <= 4 * std::numbers::pi - kMinTotalTurning;
}

}  // namespace geodesic
