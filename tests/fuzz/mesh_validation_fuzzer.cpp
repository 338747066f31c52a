// Fuzz target for TriangleMesh::Create on raw arrays, as an upload of arrays reaches it.
//
// Input layout: byte 0 is a mode, byte 1 the vertex count (0..255); then the coordinates, then
// face indices until the input ends. Mode bit 0: coordinates are raw little-endian doubles
// (NaN, infinities, huge values) instead of one signed byte each (a small grid, where
// coincident and collinear points are common). Mode bit 1: indices are raw little-endian
// uint32 instead of one byte each taken modulo (vertex count + 2) (mostly in range, a few not).
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

#include "absl/status/statusor.h"
#include "core/triangle_mesh.h"
#include "tests/fuzz/mesh_invariants.h"

namespace {

class ByteReader {
 public:
  ByteReader(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
  bool Has(std::size_t n) const { return size_ - pos_ >= n; }
  std::uint8_t Byte() { return data_[pos_++]; }
  template <typename T>
  T Raw() {
    T value;
    std::memcpy(&value, data_ + pos_, sizeof(T));
    pos_ += sizeof(T);
    return value;
  }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace geodesic;
  ByteReader in(data, size);
  if (!in.Has(2)) return 0;
  const std::uint8_t mode = in.Byte();
  const bool raw_doubles = mode & 1, raw_indices = mode & 2;
  const std::size_t num_vertices = in.Byte();

  std::vector<Vec3> positions(num_vertices);
  for (Vec3& p : positions) {
    for (double* c : {&p.x, &p.y, &p.z}) {
      if (raw_doubles) {
        if (!in.Has(sizeof(double))) return 0;
        *c = in.Raw<double>();
      } else {
        if (!in.Has(1)) return 0;
        *c = static_cast<std::int8_t>(in.Byte());
      }
    }
  }
  std::vector<Triangle> triangles;
  while (true) {
    Triangle t;
    bool complete = true;
    for (VertexId& v : t) {
      if (raw_indices) {
        if (!(complete = in.Has(sizeof(std::uint32_t)))) break;
        v = in.Raw<std::uint32_t>();
      } else {
        if (!(complete = in.Has(1))) break;
        v = in.Byte() % (num_vertices + 2);
      }
    }
    if (!complete) break;
    triangles.push_back(t);
  }

  const std::vector<Vec3> positions_in = positions;
  const std::vector<Triangle> triangles_in = triangles;
  absl::StatusOr<TriangleMesh> mesh =
      TriangleMesh::Create(std::move(positions), std::move(triangles));
  if (!mesh.ok()) {
    fuzz::Require(mesh.status().code() == absl::StatusCode::kInvalidArgument,
                  "rejected arrays are INVALID_ARGUMENT");
    fuzz::Require(!mesh.status().message().empty(), "a rejection says why");
    return 0;
  }
  fuzz::RequireValidMesh(*mesh);
  // Create keeps the arrays as given: nothing is reordered, merged or dropped.
  fuzz::Require(
      mesh->num_vertices() == positions_in.size() && mesh->num_faces() == triangles_in.size(),
      "validation keeps every vertex and face");
  for (std::size_t v = 0; v < positions_in.size(); ++v) {
    fuzz::Require(mesh->positions()[v] == positions_in[v], "positions are kept");
  }
  for (std::size_t f = 0; f < triangles_in.size(); ++f) {
    fuzz::Require(mesh->triangles()[f] == triangles_in[f], "triangles are kept");
  }
  return 0;
}
