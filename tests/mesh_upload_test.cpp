// UploadMesh stream assembly (server/mesh_upload.h) without a server: chunking, declared sizes,
// limits, and the memory a header alone may make the server hold.
#include "server/mesh_upload.h"

#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "core/mesh_io.h"
#include "gtest/gtest.h"
#include "tests/analytic_meshes.h"

namespace geodesic::service {
namespace {

v1::MeshChunk RawHeader(std::uint64_t num_vertices, std::uint64_t num_faces) {
  v1::MeshChunk chunk;
  chunk.mutable_header()->mutable_raw()->set_num_vertices(num_vertices);
  chunk.mutable_header()->mutable_raw()->set_num_faces(num_faces);
  return chunk;
}

v1::MeshChunk FileHeader(const std::string& format, std::uint64_t size_bytes) {
  v1::MeshChunk chunk;
  chunk.mutable_header()->mutable_file()->set_format(format);
  chunk.mutable_header()->mutable_file()->set_size_bytes(size_bytes);
  return chunk;
}

// The mesh as raw chunks: a header, then `per_chunk` values of each array per message.
std::vector<v1::MeshChunk> RawChunks(const TriangleMesh& mesh, int per_chunk) {
  std::vector<double> coordinates;
  for (const Vec3& p : mesh.positions()) coordinates.insert(coordinates.end(), {p.x, p.y, p.z});
  std::vector<VertexId> indices;
  for (const Triangle& t : mesh.triangles()) indices.insert(indices.end(), t.begin(), t.end());
  std::vector<v1::MeshChunk> chunks = {RawHeader(mesh.num_vertices(), mesh.num_faces())};
  for (std::size_t i = 0; i < coordinates.size(); i += per_chunk) {
    v1::MeshChunk chunk;
    for (std::size_t k = i; k < std::min(coordinates.size(), i + per_chunk); ++k) {
      chunk.add_positions(coordinates[k]);
    }
    chunks.push_back(chunk);
  }
  for (std::size_t i = 0; i < indices.size(); i += per_chunk) {
    v1::MeshChunk chunk;
    for (std::size_t k = i; k < std::min(indices.size(), i + per_chunk); ++k) {
      chunk.add_triangles(indices[k]);
    }
    chunks.push_back(chunk);
  }
  return chunks;
}

// The status code of assembling the whole stream.
absl::StatusCode UploadCode(const std::vector<v1::MeshChunk>& chunks,
                            const UploadLimits& limits = {}) {
  return AssembleUploadedMesh(chunks, limits).status().code();
}

void ExpectSameMesh(const TriangleMesh& a, const TriangleMesh& b) {
  ASSERT_EQ(a.num_vertices(), b.num_vertices());
  ASSERT_EQ(a.num_faces(), b.num_faces());
  for (std::size_t v = 0; v < a.num_vertices(); ++v) EXPECT_EQ(a.positions()[v], b.positions()[v]);
  for (std::size_t f = 0; f < a.num_faces(); ++f) EXPECT_EQ(a.triangles()[f], b.triangles()[f]);
}

TEST(MeshUploadTest, RawArraysGiveTheSameMeshHoweverTheyAreSplit) {
  const TriangleMesh mesh = analytic::MakeGrid(6, 5, 1.0);
  for (int per_chunk : {1, 7, 1000}) {
    absl::StatusOr<TriangleMesh> uploaded = AssembleUploadedMesh(RawChunks(mesh, per_chunk), {});
    ASSERT_TRUE(uploaded.ok()) << uploaded.status();
    ExpectSameMesh(mesh, *uploaded);
  }
}

TEST(MeshUploadTest, FileBytesAreLoadedWhole) {
  const TriangleMesh mesh = analytic::MakeGrid(4, 4, 2.0);
  absl::StatusOr<std::string> ply = EncodeMesh(mesh, "ply");
  ASSERT_TRUE(ply.ok());
  std::vector<v1::MeshChunk> chunks = {FileHeader("ply", ply->size())};
  for (std::size_t i = 0; i < ply->size(); i += 100)
    chunks.emplace_back().set_file_bytes(ply->substr(i, 100));
  absl::StatusOr<TriangleMesh> uploaded = AssembleUploadedMesh(chunks, {});
  ASSERT_TRUE(uploaded.ok()) << uploaded.status();
  ExpectSameMesh(mesh, *uploaded);
}

TEST(MeshUploadTest, RejectsStreamsThatBreakTheHeader) {
  const TriangleMesh mesh = analytic::MakeGrid(3, 3, 1.0);
  std::vector<v1::MeshChunk> chunks = RawChunks(mesh, 4);

  std::vector<v1::MeshChunk> no_header(chunks.begin() + 1, chunks.end());
  EXPECT_EQ(UploadCode(no_header), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(UploadCode({}), absl::StatusCode::kInvalidArgument);

  std::vector<v1::MeshChunk> short_stream(chunks.begin(), chunks.end() - 1);
  EXPECT_EQ(UploadCode(short_stream), absl::StatusCode::kInvalidArgument);

  std::vector<v1::MeshChunk> too_long = chunks;
  too_long.emplace_back().add_triangles(0);
  EXPECT_EQ(UploadCode(too_long), absl::StatusCode::kInvalidArgument);

  std::vector<v1::MeshChunk> mixed = chunks;
  mixed.emplace_back().set_file_bytes("v 0 0 0\n");
  EXPECT_EQ(UploadCode(mixed), absl::StatusCode::kInvalidArgument);

  EXPECT_EQ(UploadCode({FileHeader("3ds", 0)}), absl::StatusCode::kInvalidArgument);
}

TEST(MeshUploadTest, DeclaredSizesOverTheLimitsAreResourceExhausted) {
  const UploadLimits limits{.max_mesh_vertices = 10, .max_mesh_faces = 10, .max_file_bytes = 50};
  EXPECT_EQ(UploadCode({RawHeader(11, 1)}, limits), absl::StatusCode::kResourceExhausted);
  EXPECT_EQ(UploadCode({RawHeader(3, 11)}, limits), absl::StatusCode::kResourceExhausted);
  EXPECT_EQ(UploadCode({FileHeader("obj", 51)}, limits), absl::StatusCode::kResourceExhausted);
  // An undeclared file size is held to the limit as the bytes arrive.
  std::vector<v1::MeshChunk> unsized = {FileHeader("obj", 0)};
  unsized.emplace_back().set_file_bytes(std::string(30, ' '));
  unsized.emplace_back().set_file_bytes(std::string(30, ' '));
  EXPECT_EQ(UploadCode(unsized, limits), absl::StatusCode::kResourceExhausted);
}

// Regression: the buffers used to be reserved for the declared sizes, so one header of a few
// bytes declaring 100 million vertices and 200 million faces made the server request ~4.8 GB
// before any data arrived. The mesh_upload fuzz target checks the same bound on every input.
TEST(MeshUploadTest, AHeaderAloneDoesNotReserveTheDeclaredSizes) {
  const UploadLimits limits;  // the server's defaults
  MeshUploadAssembler raw(limits);
  ASSERT_TRUE(raw.Absorb(RawHeader(limits.max_mesh_vertices, limits.max_mesh_faces)).ok());
  // (+ 64: an empty std::string still counts its small inline buffer.)
  EXPECT_LE(raw.buffer_capacity_bytes(), 2 * MeshUploadAssembler::kMaxReserveBytes + 64);

  MeshUploadAssembler file(limits);
  ASSERT_TRUE(file.Absorb(FileHeader("stl", limits.max_file_bytes)).ok());
  EXPECT_LE(file.buffer_capacity_bytes(), MeshUploadAssembler::kMaxReserveBytes + 64);
}

// Regression: a raw upload declaring zero faces passed null pointers to memcpy (undefined
// behaviour, even for zero bytes); it is an ordinary validation error.
TEST(MeshUploadTest, ZeroFacesIsAValidationError) {
  std::vector<v1::MeshChunk> chunks = {RawHeader(1, 0)};
  chunks.back().add_positions(0);
  chunks.back().add_positions(0);
  chunks.back().add_positions(0);
  absl::StatusOr<TriangleMesh> mesh = AssembleUploadedMesh(chunks, {});
  EXPECT_EQ(mesh.status().code(), absl::StatusCode::kInvalidArgument);
}

// A name the store could not read back is refused on the header, for raw and file uploads alike;
// the longest accepted name is kMaxMeshNameBytes.
TEST(MeshUploadTest, ANameLongerThanTheStoreCanHoldIsRefusedOnTheHeader) {
  const TriangleMesh mesh = analytic::MakeGrid(3, 3, 1.0);
  std::vector<v1::MeshChunk> chunks = RawChunks(mesh, 100);
  chunks[0].mutable_header()->set_name(std::string(kMaxMeshNameBytes, 'x'));
  EXPECT_TRUE(AssembleUploadedMesh(chunks, {}).ok());
  chunks[0].mutable_header()->set_name(std::string(kMaxMeshNameBytes + 1, 'x'));
  MeshUploadAssembler raw({});
  const absl::Status refused = raw.Absorb(chunks[0]);
  EXPECT_EQ(refused.code(), absl::StatusCode::kInvalidArgument) << refused;
  EXPECT_NE(refused.message().find(absl::StrCat(kMaxMeshNameBytes + 1, " bytes")),
            std::string::npos)
      << refused;
  EXPECT_NE(refused.message().find(absl::StrCat(kMaxMeshNameBytes)), std::string::npos) << refused;

  v1::MeshChunk file = FileHeader("obj", 0);
  file.mutable_header()->set_name(std::string(kMaxMeshNameBytes + 1, 'x'));
  MeshUploadAssembler from_file({});
  EXPECT_EQ(from_file.Absorb(file).code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace geodesic::service
