// Assembling an UploadMesh stream (a header, then raw arrays or file bytes) into a mesh.
//
// Transport-free: the UploadMesh reactor feeds each received MeshChunk to Absorb() and, at the
// end of the client's stream, calls CheckComplete() and BuildMesh(). Keeping the rules here,
// away from gRPC, lets tests and fuzzers drive the exact code the server runs.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/triangle_mesh.h"
#include "geodesic/v1/geodesic.pb.h"

namespace geodesic::service {

// The longest mesh name (bytes of UTF-8) an upload may carry; a longer name is refused on the
// upload's header (INVALID_ARGUMENT). A name is a label, such as a file name (NAME_MAX is 255),
// and every listed mesh carries it in ListMeshes: at 1 KiB, thousands of listed meshes still fit
// one message. Names count in the mesh cache budget (MeshCache).
inline constexpr std::size_t kMaxMeshNameBytes = 1024;
// The longest name the store reads and writes: the 1 MiB that uploads could carry before the
// limit above, so that stores written then still load. Every name an upload is acknowledged with
// can be read back.
inline constexpr std::size_t kMaxStoredNameBytes = std::size_t{1} << 20;
static_assert(kMaxMeshNameBytes <= kMaxStoredNameBytes);

// The largest file upload a server accepting `max_mesh_vertices` vertices takes when
// --max-upload-bytes is not given: 1 KiB per vertex (the most verbose spelling of a mesh the
// readers accept, ASCII STL, takes about 500 bytes per vertex: two facets of ~250 bytes), at least
// 1 MiB (room for headers and comments of small meshes) and at most 4 GiB. A file's bytes are
// held until it is parsed, so this bounds what a file upload can make the server hold.
inline constexpr std::uint64_t kMinDefaultFileBytes = std::uint64_t{1} << 20;
inline constexpr std::uint64_t kMaxFileBytes = std::uint64_t{4} << 30;
inline constexpr std::uint64_t kDefaultFileBytesPerVertex = 1024;
inline constexpr std::uint64_t DefaultMaxFileBytes(std::uint64_t max_mesh_vertices) {
  const std::uint64_t per_vertex = max_mesh_vertices > kMaxFileBytes / kDefaultFileBytesPerVertex
                                       ? kMaxFileBytes
                                       : kDefaultFileBytesPerVertex * max_mesh_vertices;
  return per_vertex < kMinDefaultFileBytes ? kMinDefaultFileBytes : per_vertex;
}

// What one upload may declare. Exceeding a limit is RESOURCE_EXHAUSTED. These are also the
// defaults of ServiceLimits, whose --max-vertices, --max-faces and --max-upload-bytes flags the
// service passes here.
struct UploadLimits {
  std::uint64_t max_mesh_vertices = 10'000'000;
  std::uint64_t max_mesh_faces = 20'000'000;
  // File bytes, checked on the declared size and on every message as it arrives.
  std::uint64_t max_file_bytes = DefaultMaxFileBytes(10'000'000);  // 4 GiB
};

// RESOURCE_EXHAUSTED, naming the server flag, when a mesh has more vertices or faces than the
// limits allow. Raw uploads are checked on their header; files once they are parsed.
absl::Status CheckMeshSize(const UploadLimits& limits, std::uint64_t num_vertices,
                           std::uint64_t num_faces);

class MeshUploadAssembler {
 public:
  // Buffers are reserved up front for at most this many bytes per array, whatever the header
  // declares: a header is a few bytes, so trusting its sizes would let one small message make
  // the server allocate gigabytes. Larger uploads grow their buffers as data arrives.
  static constexpr std::size_t kMaxReserveBytes = std::size_t{16} << 20;  // 16 MiB

  explicit MeshUploadAssembler(UploadLimits limits) : limits_(limits) {}

  // Appends one message of the stream. The first must carry a header with a raw or file layout;
  // later headers are ignored. Errors: INVALID_ARGUMENT (no header, data of the other kind,
  // more data than declared, unsupported format, a name over kMaxMeshNameBytes), RESOURCE_EXHAUSTED
  // (a declared size over the limits, or an undeclared file size growing past max_file_bytes).
  // After an error the assembler must not be fed again.
  absl::Status Absorb(const v1::MeshChunk& chunk);

  // At the end of the stream: the header arrived and the data matches the declared sizes.
  absl::Status CheckComplete() const;

  // Parses (file) or validates (raw arrays) the received data; see LoadMeshFromBytes and
  // TriangleMesh::Create for the errors. Releases the buffers: call once, after CheckComplete().
  absl::StatusOr<TriangleMesh> BuildMesh();

  // Frees the received data (BuildMesh does it too); the header and bytes_received() stay.
  void ReleaseBuffers();

  const std::optional<v1::MeshUploadHeader>& header() const { return header_; }
  const UploadLimits& limits() const { return limits_; }
  bool is_raw() const { return header_.has_value() && header_->has_raw(); }
  // The raw arrays received so far (x, y, z per vertex; three indices per face).
  std::span<const double> raw_coordinates() const { return coordinates_; }
  std::span<const VertexId> raw_triangles() const { return indices_; }
  // Serialized size of every message absorbed.
  std::size_t bytes_received() const { return bytes_received_; }
  // Bytes of buffer capacity currently held (for memory accounting and its tests).
  std::size_t buffer_capacity_bytes() const;

 private:
  absl::Status AbsorbHeader(const v1::MeshChunk& chunk);

  const UploadLimits limits_;
  std::optional<v1::MeshUploadHeader> header_;
  std::vector<double> coordinates_;
  std::vector<VertexId> indices_;
  std::string file_bytes_;
  std::size_t bytes_received_ = 0;
};

// The whole stream at once: Absorb each chunk, CheckComplete, BuildMesh.
absl::StatusOr<TriangleMesh> AssembleUploadedMesh(std::span<const v1::MeshChunk> chunks,
                                                  const UploadLimits& limits);

}  // namespace geodesic::service
