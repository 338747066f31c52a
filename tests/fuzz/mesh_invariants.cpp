#include "tests/fuzz/mesh_invariants.h"

#include <cmath>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "absl/status/statusor.h"
#include "core/mesh_io.h"

namespace geodesic::fuzz {
namespace {

bool IsFloat(double value) { return static_cast<double>(static_cast<float>(value)) == value; }

}  // namespace

void RequireValidMesh(const TriangleMesh& mesh) {
  const std::size_t nv = mesh.num_vertices();
  const std::size_t nf = mesh.num_faces();
  Require(nv > 0 && nf > 0, "an accepted mesh has vertices and faces");
  for (const Vec3& p : mesh.positions()) {
    Require(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z), "positions are finite");
  }
  std::vector<std::uint8_t> used(nv, 0);
  std::size_t boundary_halfedges = 0;
  for (FaceId f = 0; f < nf; ++f) {
    const Triangle& t = mesh.triangle(f);
    for (VertexId v : t) {
      Require(v < nv, "face indices are in range");
      used[v] = 1;
    }
    Require(t[0] != t[1] && t[1] != t[2] && t[0] != t[2], "a face has three distinct corners");
    for (int corner = 0; corner < 3; ++corner) {
      const HalfedgeId h = TriangleMesh::halfedge(f, corner);
      const VertexId from = t[corner], to = t[(corner + 1) % 3];
      const double length = mesh.edge_length(h);
      Require(std::isfinite(length) && length > 0, "edge lengths are positive and finite");
      Require(length == Distance(mesh.position(from), mesh.position(to)),
              "edge length is the distance of its end points");
      const HalfedgeId o = mesh.opposite(h);
      if (o == kInvalidIndex) {
        ++boundary_halfedges;
        Require(mesh.is_boundary_vertex(from) && mesh.is_boundary_vertex(to),
                "the ends of a boundary edge are boundary vertices");
        continue;
      }
      Require(o < 3 * nf && o != h, "opposite half-edge in range");
      Require(mesh.opposite(o) == h, "opposite is an involution");
      const Triangle& u = mesh.triangle(TriangleMesh::face_of(o));
      const VertexId ofrom = u[o % 3], oto = u[(o % 3 + 1) % 3];
      Require((ofrom == from && oto == to) || (ofrom == to && oto == from),
              "opposite half-edges join the same two vertices");
    }
  }
  Require(mesh.has_boundary() == (boundary_halfedges > 0), "has_boundary matches the edges");
  Require((3 * nf - boundary_halfedges) % 2 == 0, "interior half-edges pair up");
  Require(mesh.num_edges() == (3 * nf - boundary_halfedges) / 2 + boundary_halfedges,
          "edge count matches the half-edges");
  std::size_t corners = 0;
  for (VertexId v = 0; v < nv; ++v) {
    const auto around = mesh.vertex_corners(v);
    corners += around.size();
    Require(around.empty() == !used[v], "a vertex has corners exactly when a face uses it");
    if (around.empty()) Require(!mesh.is_boundary_vertex(v), "isolated vertices are interior");
    for (HalfedgeId h : around) {
      Require(h < 3 * nf && mesh.triangle(TriangleMesh::face_of(h))[h % 3] == v,
              "vertex corners name the vertex");
    }
  }
  Require(corners == 3 * nf, "every corner is listed once");
}

bool SameMesh(const TriangleMesh& a, const TriangleMesh& b) {
  if (a.num_vertices() != b.num_vertices() || a.num_faces() != b.num_faces()) return false;
  for (std::size_t v = 0; v < a.num_vertices(); ++v) {
    if (!(a.positions()[v] == b.positions()[v])) return false;
  }
  for (std::size_t f = 0; f < a.num_faces(); ++f) {
    if (a.triangles()[f] != b.triangles()[f]) return false;
  }
  return true;
}

void RequireRoundTrips(const TriangleMesh& mesh) {
  std::vector<std::string_view> formats = {"obj", "off", "ply"};
  bool stl_exact = true;
  for (const Vec3& p : mesh.positions()) {
    stl_exact = stl_exact && IsFloat(p.x) && IsFloat(p.y) && IsFloat(p.z);
  }
  for (VertexId v = 0; v < mesh.num_vertices() && stl_exact; ++v) {
    stl_exact = !mesh.vertex_corners(v).empty();
  }
  // STL numbers vertices by first appearance in the face list; only then is its reload the
  // same mesh.
  VertexId next = 0;
  for (const Triangle& t : mesh.triangles()) {
    for (VertexId v : t) {
      if (v == next) ++next;
      stl_exact = stl_exact && v < next;
    }
  }
  // STL welds corners by position (with -0 == +0), so distinct vertices must stay apart.
  if (stl_exact) {
    std::set<std::tuple<double, double, double>> seen;
    for (const Vec3& p : mesh.positions()) {
      stl_exact = stl_exact && seen.emplace(p.x + 0.0, p.y + 0.0, p.z + 0.0).second;
    }
  }
  if (stl_exact) formats.push_back("stl");
  for (std::string_view format : formats) {
    absl::StatusOr<std::string> bytes = EncodeMesh(mesh, format);
    Require(bytes.ok(), "an accepted mesh can be encoded");
    absl::StatusOr<TriangleMesh> again = LoadMeshFromBytes(*bytes, format);
    if (!again.ok()) {
      std::fprintf(stderr, "%.*s reload failed: %s\n", static_cast<int>(format.size()),
                   format.data(), std::string(again.status().message()).c_str());
    }
    Require(again.ok(), "an encoded mesh loads again");
    Require(SameMesh(mesh, *again), "an encoded mesh loads back to the same mesh");
  }
}

}  // namespace geodesic::fuzz
