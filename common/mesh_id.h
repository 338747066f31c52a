// Content-derived mesh ids: the same vertex and face arrays always get the same id, so an upload
// of a mesh the server already holds is recognised and stored once. The client computes them too
// (to route a call by mesh id), so the type lives here, below both.
#pragma once

#include <compare>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <string_view>

#include "absl/status/statusor.h"
#include "core/triangle_mesh.h"

namespace geodesic {

// A mesh id: XXH3-128 (libxxhash) over the canonical arrays of the validated mesh, as 32
// lower-case hex digits. The canonical form is: the vertex count and face count as little-endian
// uint64, then every position as three IEEE-754 doubles, then every triangle as three uint32
// indices, all in mesh order. A mesh uploaded as raw arrays and the same mesh read from a file
// get the same id whenever the file reader produces the same arrays.
//
// A value is either empty (default-constructed: "no id yet") or well-formed: the only ways to
// make one are hashing a mesh and parsing text, and parsing checks the format.
class MeshId {
 public:
  MeshId() = default;

  // The id of a validated mesh.
  static MeshId Of(const TriangleMesh& mesh);
  // The same id from unvalidated Vec3 / Triangle arrays (what a client uploads). Equal to Of()
  // of the mesh TriangleMesh::Create builds from them, since Create keeps its arrays as given.
  static MeshId OfArrays(std::span<const Vec3> positions, std::span<const Triangle> triangles);
  // The same from flat arrays (x, y, z per vertex; three indices per face), as a raw upload
  // arrives: lets the server recognise a re-upload without validating it again. The sizes must
  // be multiples of 3.
  static MeshId OfArrays(std::span<const double> coordinates,
                         std::span<const std::uint32_t> indices);

  // InvalidArgument, with the (shortened) text in the message, unless `text` is 32 lower-case
  // hex digits. `what` names the field in the message ("mesh_id", "--mesh-id").
  static absl::StatusOr<MeshId> Parse(std::string_view text, std::string_view what = "mesh_id");
  static bool IsWellFormed(std::string_view text);

  bool empty() const { return hex_.empty(); }
  const std::string& str() const { return hex_; }

  friend bool operator==(const MeshId&, const MeshId&) = default;
  friend std::strong_ordering operator<=>(const MeshId& a, const MeshId& b) {
    return a.hex_ <=> b.hex_;
  }
  template <typename H>
  friend H AbslHashValue(H state, const MeshId& id) {
    return H::combine(std::move(state), id.hex_);
  }

 private:
  explicit MeshId(std::string hex) : hex_(std::move(hex)) {}
  std::string hex_;
};

}  // namespace geodesic

template <>
struct std::hash<geodesic::MeshId> {
  std::size_t operator()(const geodesic::MeshId& id) const {
    return std::hash<std::string>()(id.str());
  }
};
