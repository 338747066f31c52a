#include "common/mesh_id.h"

#include <bit>
#include <cstdint>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "xxhash.h"

namespace geodesic {
namespace {

static_assert(std::endian::native == std::endian::little,
              "the canonical byte layout is defined as little-endian");
static_assert(sizeof(Vec3) == 3 * sizeof(double), "Vec3 must be three packed doubles");
static_assert(sizeof(Triangle) == 3 * sizeof(VertexId), "Triangle must be three packed indices");

// The one hash behind every id.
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

MeshId MeshId::Of(const TriangleMesh& mesh) { return OfArrays(mesh.positions(), mesh.triangles()); }

MeshId MeshId::OfArrays(std::span<const Vec3> positions, std::span<const Triangle> triangles) {
  return MeshId(HashCanonicalArrays(positions.size(), triangles.size(), positions.data(),
                                    positions.size_bytes(), triangles.data(),
                                    triangles.size_bytes()));
}

MeshId MeshId::OfArrays(std::span<const double> coordinates,
                        std::span<const std::uint32_t> indices) {
  // Three packed doubles per Vec3 and three packed indices per Triangle (asserted above), so
  // the flat arrays have exactly the bytes of the mesh's arrays.
  return MeshId(HashCanonicalArrays(coordinates.size() / 3, indices.size() / 3, coordinates.data(),
                                    coordinates.size_bytes(), indices.data(),
                                    indices.size_bytes()));
}

bool MeshId::IsWellFormed(std::string_view text) {
  if (text.size() != 32) return false;
  for (char c : text) {
    if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'))) return false;
  }
  return true;
}

absl::StatusOr<MeshId> MeshId::Parse(std::string_view text, std::string_view what) {
  const std::string field(what);
  if (text.empty()) return absl::InvalidArgumentError(absl::StrCat(field, " is empty"));
  if (!IsWellFormed(text)) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, " \"", std::string(text.substr(0, 64)),
                     "\" is malformed (expected 32 lower-case hex digits)"));
  }
  return MeshId(std::string(text));
}

}  // namespace geodesic
