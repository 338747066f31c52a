#include "server/mesh_upload.h"

#include <algorithm>
#include <cstring>
#include <utility>

#include "absl/strings/str_cat.h"
#include "core/mesh_io.h"

namespace geodesic::service {
namespace {

// Reserves room for `declared` elements, but never more than kMaxReserveBytes.
template <typename Container>
void ReserveCapped(Container& buffer, std::uint64_t declared) {
  using Element = typename Container::value_type;
  const std::uint64_t cap = MeshUploadAssembler::kMaxReserveBytes / sizeof(Element);
  buffer.reserve(static_cast<std::size_t>(std::min(declared, cap)));
}

}  // namespace

absl::Status CheckMeshSize(const UploadLimits& limits, std::uint64_t num_vertices,
                           std::uint64_t num_faces) {
  if (num_vertices > limits.max_mesh_vertices) {
    return absl::ResourceExhaustedError(
        absl::StrCat("mesh has ", num_vertices, " vertices; the server accepts at most ",
                     limits.max_mesh_vertices, " (--max-vertices)"));
  }
  if (num_faces > limits.max_mesh_faces) {
    return absl::ResourceExhaustedError(absl::StrCat("mesh has ", num_faces,
                                                     " faces; the server accepts at most ",
                                                     limits.max_mesh_faces, " (--max-faces)"));
  }
  return absl::OkStatus();
}

absl::Status MeshUploadAssembler::AbsorbHeader(const v1::MeshChunk& chunk) {
  if (!chunk.has_header() || chunk.header().source_case() == v1::MeshUploadHeader::SOURCE_NOT_SET) {
    return absl::InvalidArgumentError(
        "the first upload message must carry a header with a raw or file layout");
  }
  if (chunk.header().name().size() > kMaxMeshNameBytes) {
    // Refused before anything is stored: the store could not read the name back.
    return absl::InvalidArgumentError(absl::StrCat("mesh name has ", chunk.header().name().size(),
                                                   " bytes; the server accepts names of at most ",
                                                   kMaxMeshNameBytes, " bytes"));
  }
  header_ = chunk.header();
  if (header_->has_raw()) {
    const v1::RawMeshLayout& raw = header_->raw();
    if (absl::Status status = CheckMeshSize(limits_, raw.num_vertices(), raw.num_faces());
        !status.ok()) {
      return status;
    }
    ReserveCapped(coordinates_, 3 * raw.num_vertices());
    ReserveCapped(indices_, 3 * raw.num_faces());
    return absl::OkStatus();
  }
  const v1::MeshFileLayout& file = header_->file();
  if (!IsSupportedMeshFormat(file.format())) {
    return absl::InvalidArgumentError(absl::StrCat("unsupported mesh format \"",
                                                   file.format().substr(0, 32),
                                                   "\" (expected obj, off, ply or stl)"));
  }
  if (file.size_bytes() > limits_.max_file_bytes) {
    return absl::ResourceExhaustedError(absl::StrCat(
        "mesh file declares ", file.size_bytes(), " bytes; the server accepts at most ",
        limits_.max_file_bytes, " (--max-upload-bytes)"));
  }
  ReserveCapped(file_bytes_, file.size_bytes());
  return absl::OkStatus();
}

absl::Status MeshUploadAssembler::Absorb(const v1::MeshChunk& chunk) {
  bytes_received_ += chunk.ByteSizeLong();
  if (!header_.has_value()) {
    if (absl::Status status = AbsorbHeader(chunk); !status.ok()) return status;
  }
  if (header_->has_raw()) {
    if (!chunk.file_bytes().empty()) {
      return absl::InvalidArgumentError("file_bytes sent in an upload declared as raw arrays");
    }
    const v1::RawMeshLayout& raw = header_->raw();
    if (coordinates_.size() + chunk.positions_size() > 3 * raw.num_vertices()) {
      return absl::InvalidArgumentError(absl::StrCat(
          "upload sent more coordinates than the declared ", raw.num_vertices(), " vertices"));
    }
    if (indices_.size() + chunk.triangles_size() > 3 * raw.num_faces()) {
      return absl::InvalidArgumentError(absl::StrCat(
          "upload sent more face indices than the declared ", raw.num_faces(), " faces"));
    }
    coordinates_.insert(coordinates_.end(), chunk.positions().begin(), chunk.positions().end());
    indices_.insert(indices_.end(), chunk.triangles().begin(), chunk.triangles().end());
    return absl::OkStatus();
  }
  if (chunk.positions_size() > 0 || chunk.triangles_size() > 0) {
    return absl::InvalidArgumentError("raw arrays sent in an upload declared as a file");
  }
  const std::uint64_t declared = header_->file().size_bytes();
  const std::uint64_t limit = declared > 0 ? declared : limits_.max_file_bytes;
  if (file_bytes_.size() + chunk.file_bytes().size() > limit) {
    return declared > 0 ? absl::InvalidArgumentError(absl::StrCat(
                              "upload sent more than the declared ", declared, " file bytes"))
                        : absl::ResourceExhaustedError(
                              absl::StrCat("mesh file exceeds the server's limit of ",
                                           limits_.max_file_bytes, " bytes (--max-upload-bytes)"));
  }
  file_bytes_.append(chunk.file_bytes());
  return absl::OkStatus();
}

absl::Status MeshUploadAssembler::CheckComplete() const {
  if (!header_.has_value())
    return absl::InvalidArgumentError(
        "empty upload: no header received (the stream ended before its first message, or that "
        "message could not be parsed: a string field that is not UTF-8, such as the name)");
  if (header_->has_raw()) {
    const v1::RawMeshLayout& raw = header_->raw();
    if (coordinates_.size() != 3 * raw.num_vertices()) {
      return absl::InvalidArgumentError(
          absl::StrCat("upload ended after ", coordinates_.size(), " coordinates; the declared ",
                       raw.num_vertices(), " vertices need ", 3 * raw.num_vertices()));
    }
    if (indices_.size() != 3 * raw.num_faces()) {
      return absl::InvalidArgumentError(
          absl::StrCat("upload ended after ", indices_.size(), " face indices; the declared ",
                       raw.num_faces(), " faces need ", 3 * raw.num_faces()));
    }
  } else if (header_->file().size_bytes() > 0 &&
             file_bytes_.size() != header_->file().size_bytes()) {
    return absl::InvalidArgumentError(absl::StrCat("upload ended after ", file_bytes_.size(),
                                                   " of the declared ",
                                                   header_->file().size_bytes(), " file bytes"));
  }
  return absl::OkStatus();
}

absl::StatusOr<TriangleMesh> MeshUploadAssembler::BuildMesh() {
  if (absl::Status status = CheckComplete(); !status.ok()) return status;
  if (header_->has_file()) {
    const std::string bytes = std::move(file_bytes_);
    file_bytes_.clear();
    return LoadMeshFromBytes(bytes, header_->file().format());
  }
  static_assert(sizeof(Vec3) == 3 * sizeof(double) && sizeof(Triangle) == 3 * sizeof(VertexId));
  std::vector<Vec3> positions(coordinates_.size() / 3);
  for (std::size_t v = 0; v < positions.size(); ++v) {
    positions[v] = {coordinates_[3 * v], coordinates_[3 * v + 1], coordinates_[3 * v + 2]};
  }
  std::vector<double>().swap(coordinates_);
  std::vector<Triangle> triangles(indices_.size() / 3);
  if (!indices_.empty()) {
    std::memcpy(triangles.data(), indices_.data(), indices_.size() * sizeof(VertexId));
  }
  std::vector<VertexId>().swap(indices_);
  return TriangleMesh::Create(std::move(positions), std::move(triangles));
}

void MeshUploadAssembler::ReleaseBuffers() {
  std::vector<double>().swap(coordinates_);
  std::vector<VertexId>().swap(indices_);
  std::string().swap(file_bytes_);
}

std::size_t MeshUploadAssembler::buffer_capacity_bytes() const {
  return coordinates_.capacity() * sizeof(double) + indices_.capacity() * sizeof(VertexId) +
         file_bytes_.capacity();
}

absl::StatusOr<TriangleMesh> AssembleUploadedMesh(std::span<const v1::MeshChunk> chunks,
                                                  const UploadLimits& limits) {
  MeshUploadAssembler assembler(limits);
  for (const v1::MeshChunk& chunk : chunks) {
    if (absl::Status status = assembler.Absorb(chunk); !status.ok()) return status;
  }
  return assembler.BuildMesh();
}

}  // namespace geodesic::service
