// Fuzz target for one mesh reader: the bytes of a file in GEODESIC_FUZZ_FORMAT ("obj", "off",
// "ply" or "stl"), loaded as an upload would be. Any input may be rejected; an accepted one must
// be a valid mesh that survives a write and re-read unchanged.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "absl/status/statusor.h"
#include "core/mesh_io.h"
#include "tests/fuzz/mesh_invariants.h"

#ifndef GEODESIC_FUZZ_FORMAT
#error "define GEODESIC_FUZZ_FORMAT as the format name, e.g. \"obj\""
#endif

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace geodesic;
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  absl::StatusOr<TriangleMesh> mesh = LoadMeshFromBytes(bytes, GEODESIC_FUZZ_FORMAT);
  if (!mesh.ok()) {
    fuzz::Require(mesh.status().code() == absl::StatusCode::kInvalidArgument,
                  "a rejected file is INVALID_ARGUMENT");
    fuzz::Require(!mesh.status().message().empty(), "a rejection says why");
    return 0;
  }
  fuzz::RequireValidMesh(*mesh);
  fuzz::RequireRoundTrips(*mesh);
  return 0;
}
