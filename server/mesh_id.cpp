#include "server/mesh_id.h"

#include <bit>
#include <cstdint>

#include "absl/strings/str_format.h"
#include "xxhash.h"

namespace geodesic::service {
namespace {

static_assert(std::endian::native == std::endian::little,
              "the canonical byte layout is defined as little-endian");
static_assert(sizeof(Vec3) == 3 * sizeof(double), "Vec3 must be three packed doubles");
static_assert(sizeof(Triangle) == 3 * sizeof(VertexId), "Triangle must be three packed indices");

std::string HashCanonicalArrays(std::uint64_t num_vertices, std::uint64_t num_faces,
                                const void* positions, std::size_t position_bytes,
                                const void* triangles, std::size_t triangle_bytes) {
  XXH3_state_t* state = XXH3_createState();
  XXH3_128bits_reset(state);
  const std::uint64_t counts[2] = {num_vertices, num_faces};
  XXH3_128bits_update(state, counts, sizeof(counts));
  XXH3_128bits_update(state, positions, position_bytes);
  XXH3_128bits_update(state, triangles, triangle_bytes);
  const XXH128_hash_t hash = XXH3_128bits_digest(state);
  XXH3_freeState(state);
  return absl::StrFormat("%016x%016x", hash.high64, hash.low64);
}

}  // namespace

std::string ComputeMeshId(const TriangleMesh& mesh) {
  return HashCanonicalArrays(mesh.num_vertices(), mesh.num_faces(), mesh.positions().data(),
                             mesh.positions().size_bytes(), mesh.triangles().data(),
                             mesh.triangles().size_bytes());
}

std::string ComputeMeshIdOfArrays(std::span<const double> coordinates,
                                  std::span<const std::uint32_t> indices) {
  // Three packed doubles per Vec3 and three packed indices per Triangle (asserted above), so
  // the flat arrays have exactly the bytes of the mesh's arrays.
  return HashCanonicalArrays(coordinates.size() / 3, indices.size() / 3, coordinates.data(),
                             coordinates.size_bytes(), indices.data(), indices.size_bytes());
}

std::string ComputeMeshIdOfArrays(std::span<const Vec3> positions,
                                  std::span<const Triangle> triangles) {
  return HashCanonicalArrays(positions.size(), triangles.size(), positions.data(),
                             positions.size_bytes(), triangles.data(), triangles.size_bytes());
}

bool IsWellFormedMeshId(std::string_view id) {
  if (id.size() != 32) return false;
  for (char c : id) {
    if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'))) return false;
  }
  return true;
}

}  // namespace geodesic::service
