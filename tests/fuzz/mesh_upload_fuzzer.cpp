// Fuzz target for the UploadMesh stream assembly (server/mesh_upload.h), without gRPC.
//
// Input: a sequence of messages, each a little-endian uint16 length followed by that many bytes
// of a serialized geodesic.v1.MeshChunk; bytes that do not parse as a MeshChunk end the stream
// (gRPC would have failed the call). The server's default limits apply.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/mesh_io.h"
#include "google/protobuf/stubs/logging.h"
#include "server/mesh_upload.h"
#include "tests/fuzz/mesh_invariants.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace geodesic;
  // Invalid UTF-8 in string fields is an ordinary parse failure here; do not log each one.
  static const bool kQuietProtobuf = [] {
    google::protobuf::SetLogHandler(nullptr);
    return true;
  }();
  (void)kQuietProtobuf;
  std::vector<v1::MeshChunk> chunks;
  std::size_t pos = 0;
  while (size - pos >= 2) {
    const std::size_t length = data[pos] | static_cast<std::size_t>(data[pos + 1]) << 8;
    pos += 2;
    if (length > size - pos) break;
    v1::MeshChunk chunk;
    if (!chunk.ParseFromArray(data + pos, static_cast<int>(length))) break;
    pos += length;
    chunks.push_back(std::move(chunk));
  }

  const service::UploadLimits limits;
  service::MeshUploadAssembler assembler(limits);
  absl::Status absorbed = absl::OkStatus();
  for (const v1::MeshChunk& chunk : chunks) {
    absorbed = assembler.Absorb(chunk);
    if (!absorbed.ok()) break;
    // However large the declared sizes, memory follows the data actually received.
    fuzz::Require(
        assembler.buffer_capacity_bytes() <=
            3 * service::MeshUploadAssembler::kMaxReserveBytes + 2 * assembler.bytes_received(),
        "upload buffers are bounded by the data received");
  }
  if (!absorbed.ok()) {
    fuzz::Require(absorbed.code() == absl::StatusCode::kInvalidArgument ||
                      absorbed.code() == absl::StatusCode::kResourceExhausted,
                  "a rejected chunk is INVALID_ARGUMENT or RESOURCE_EXHAUSTED");
    return 0;
  }
  absl::StatusOr<TriangleMesh> mesh = assembler.BuildMesh();
  if (!mesh.ok()) {
    fuzz::Require(mesh.status().code() == absl::StatusCode::kInvalidArgument,
                  "a rejected upload is INVALID_ARGUMENT");
    return 0;
  }
  fuzz::RequireValidMesh(*mesh);

  // The mesh does not depend on how the data was split into messages.
  const v1::MeshUploadHeader& header = chunks.front().header();
  if (header.has_file()) {
    std::string bytes;
    for (const v1::MeshChunk& chunk : chunks) bytes += chunk.file_bytes();
    absl::StatusOr<TriangleMesh> whole = LoadMeshFromBytes(bytes, header.file().format());
    fuzz::Require(whole.ok() && fuzz::SameMesh(*mesh, *whole),
                  "a file upload is the file loaded whole");
  } else {
    std::vector<double> coordinates;
    std::vector<VertexId> indices;
    for (const v1::MeshChunk& chunk : chunks) {
      coordinates.insert(coordinates.end(), chunk.positions().begin(), chunk.positions().end());
      indices.insert(indices.end(), chunk.triangles().begin(), chunk.triangles().end());
    }
    fuzz::Require(mesh->num_vertices() == header.raw().num_vertices() &&
                      mesh->num_faces() == header.raw().num_faces() &&
                      3 * mesh->num_vertices() == coordinates.size() &&
                      3 * mesh->num_faces() == indices.size(),
                  "a raw upload has the declared sizes");
    for (std::size_t i = 0; i < coordinates.size(); ++i) {
      const Vec3& p = mesh->positions()[i / 3];
      fuzz::Require((i % 3 == 0   ? p.x
                     : i % 3 == 1 ? p.y
                                  : p.z) == coordinates[i],
                    "a raw upload keeps its coordinates");
    }
    for (std::size_t i = 0; i < indices.size(); ++i) {
      fuzz::Require(mesh->triangles()[i / 3][i % 3] == indices[i],
                    "a raw upload keeps its indices");
    }
  }
  return 0;
}
