// Immutable, compact triangle mesh shared by every query on it.
//
// A TriangleMesh is built once (from a file or from raw arrays), validated, and then only read.
// All members are const after construction, so any number of threads may run solvers over the
// same instance concurrently without locking.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "absl/status/statusor.h"

namespace geodesic {

using VertexId = std::uint32_t;
using FaceId = std::uint32_t;
// A half-edge is identified by 3 * face + corner; corner k runs from vertex k to vertex k+1 (mod 3)
// of the face, opposite to vertex k+2.
using HalfedgeId = std::uint32_t;
inline constexpr std::uint32_t kInvalidIndex = 0xFFFFFFFFu;

struct Vec3 {
  double x = 0, y = 0, z = 0;

  friend Vec3 operator+(const Vec3& a, const Vec3& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
  friend Vec3 operator-(const Vec3& a, const Vec3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
  friend Vec3 operator*(double s, const Vec3& a) { return {s * a.x, s * a.y, s * a.z}; }
  friend bool operator==(const Vec3&, const Vec3&) = default;
};
double Dot(const Vec3& a, const Vec3& b);
Vec3 Cross(const Vec3& a, const Vec3& b);
double Norm(const Vec3& a);
double Distance(const Vec3& a, const Vec3& b);

using Triangle = std::array<VertexId, 3>;

// The range of scales a mesh may have. Within it every length, squared length and area the
// solvers form stays a finite, normal double: coordinates up to 1e75 give squares up to about
// 1e151 and edges of at least 1e-75 give squares of at least 1e-150, with a margin of 1e150
// either side for the products of two squares. Past about 1e77 an area is +inf, and a mesh
// whose squares overflow or underflow would answer with unreachable vertices or "collinear"
// faces instead of distances.
inline constexpr double kMaxCoordinateMagnitude = 1e75;
inline constexpr double kMinEdgeLength = 1e-75;

class TriangleMesh {
 public:
  // Validates and builds the mesh. Errors (absl::InvalidArgumentError unless noted) name the
  // first offender:
  //   - no vertices or no faces;
  //   - a non-finite coordinate ("vertex 12 has a non-finite coordinate (nan, 0, 1)");
  //   - a coordinate beyond +-kMaxCoordinateMagnitude ("coordinates too large");
  //   - a face index out of range ("face 3 references vertex 99, but the mesh has 50 vertices");
  //   - a face that repeats a vertex or has zero area (collinear up to round-off, judged
  //     independently of the face's scale);
  //   - a face with an edge shorter than kMinEdgeLength ("too short");
  //   - a duplicate face (same three vertices as an earlier face);
  //   - a non-manifold edge (used by more than two faces);
  //   - a non-manifold vertex (its faces form more than one fan).
  // Isolated vertices (referenced by no face) and several connected components are allowed.
  // Face orientation need not be consistent: adjacency is built on undirected edges.
  static absl::StatusOr<TriangleMesh> Create(std::vector<Vec3> positions,
                                             std::vector<Triangle> triangles);

  // The same mesh with each face f measured face_scale[f] times longer: the edge lengths the
  // face's half-edges report (and fast marching reads) are multiplied, positions unchanged. A
  // per-face metric, e.g. a hole's fill lengthened to match the surface around it.
  // InvalidArgument unless there is one finite scale > 0 per face.
  static absl::StatusOr<TriangleMesh> WithScaledFaceMetric(TriangleMesh mesh,
                                                           std::span<const double> face_scale);

  std::size_t num_vertices() const { return positions_.size(); }
  std::size_t num_faces() const { return triangles_.size(); }
  std::size_t num_edges() const { return num_edges_; }

  std::span<const Vec3> positions() const { return positions_; }
  const Vec3& position(VertexId v) const { return positions_[v]; }
  std::span<const Triangle> triangles() const { return triangles_; }
  const Triangle& triangle(FaceId f) const { return triangles_[f]; }

  // The half-edge of the adjacent face that runs along the same edge, or kInvalidIndex when the
  // edge is on the boundary.
  HalfedgeId opposite(HalfedgeId h) const { return opposite_[h]; }
  // Length of the edge of half-edge h (from corner h % 3 to the next corner of face h / 3).
  double edge_length(HalfedgeId h) const { return edge_lengths_[h]; }
  static FaceId face_of(HalfedgeId h) { return h / 3; }
  static HalfedgeId halfedge(FaceId f, int corner) {
    return 3 * f + static_cast<HalfedgeId>(corner);
  }

  // Faces around vertex v, each as the half-edge (3 * face + corner) whose corner is v.
  std::span<const HalfedgeId> vertex_corners(VertexId v) const {
    return {corner_list_.data() + corner_offsets_[v], corner_list_.data() + corner_offsets_[v + 1]};
  }
  // True when v lies on a boundary edge. Isolated vertices are not boundary vertices.
  bool is_boundary_vertex(VertexId v) const { return boundary_vertex_[v] != 0; }
  bool has_boundary() const { return has_boundary_; }

  // Bytes held by this object (for cache budgets).
  std::size_t memory_bytes() const;

 private:
  TriangleMesh() = default;

  std::vector<Vec3> positions_;
  std::vector<Triangle> triangles_;
  std::vector<HalfedgeId> opposite_;           // 3 per face
  std::vector<double> edge_lengths_;           // 3 per face
  std::vector<std::uint32_t> corner_offsets_;  // num_vertices + 1
  std::vector<HalfedgeId> corner_list_;        // 3 per face
  std::vector<std::uint8_t> boundary_vertex_;
  std::size_t num_edges_ = 0;
  bool has_boundary_ = false;
};

}  // namespace geodesic
