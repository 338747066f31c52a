#include "server/mesh_geometry_reactor.h"

#include <algorithm>
#include <cstring>
#include <memory>
#include <optional>
#include <string>
#include <utility>

#include "server/mesh_repository.h"
#include "server/reactor_support.h"

namespace geodesic::service {
namespace {

// GetMeshGeometry: copying out of the immutable mesh is cheap, so it streams from gRPC's
// threads; only a mesh evicted from memory goes through a worker first, to be read back, and a
// filled mesh, to build its fills if no open-boundary query has (cancelled with the call) and
// assemble them with the mesh into one.

class MeshGeometryReactor final : public StreamingWriteReactor<v1::MeshChunk> {
 public:
  MeshGeometryReactor(ServiceState& state, grpc::CallbackServerContext* context,
                      const v1::GetMeshInfoRequest& request)
      : StreamingWriteReactor(state, context),
        mesh_id_(request.mesh_id().substr(0, 64)),
        filled_(request.filled()) {
    absl::StatusOr<MeshRepository::Location> location = state_.repository.Locate(request.mesh_id());
    if (!location.ok()) {
      FinishWith(location.status());
      return;
    }
    if (location->cached != nullptr) {
      mesh_ = std::move(location->cached);
      if (const TriangleMesh* geometry = ReadyGeometry()) {
        geometry_ = geometry;
        WriteNext();
        return;
      }
    }
    location_ = *std::move(location);
    state_.pool->Submit([this] {
      if (mesh_ == nullptr) {
        absl::StatusOr<std::shared_ptr<const CachedMesh>> mesh =
            state_.repository.Get(std::move(location_));
        if (!mesh.ok()) return FinishWith(mesh.status());
        mesh_ = *std::move(mesh);
      }
      geometry_ = ReadyGeometry();
      if (geometry_ == nullptr) {
        // The domain marches the mesh's arrays in place with the fills beside them; the call
        // streams it as one mesh of its own.
        const ExecutionContext execution{cancellation_.AsCallback(),
                                         1 + state_.pool->idle_threads()};
        absl::StatusOr<const FilledDomain*> domain =
            mesh_->mesh->open_boundary().BuildDomain(execution);
        if (!domain.ok()) return FinishWith(cancellation_.Translate(domain.status()));
        absl::StatusOr<TriangleMesh> filled = (*domain)->FilledMesh();
        if (!filled.ok()) return FinishWith(filled.status());
        // A copy of its own, held until the client has read it: in the result budget.
        absl::StatusOr<ResultBudget::Hold> held = state_.results.TryHold(filled->memory_bytes());
        if (!held.ok()) return FinishWith(held.status());
        filled_held_ = *std::move(held);
        filled_mesh_ = *std::move(filled);
        geometry_ = &*filled_mesh_;
      }
      WriteNext();
    });
  }

  void OnDone() override {
    AfterGrpcCallsBack(this);
    RequestLog::Line line = StartCallLine("GetMeshGeometry", context_);
    line.Add("mesh", mesh_id_);
    if (filled_) line.Add("filled", "true");
    WriteCallLine(state_.log, line, start_, status_);
    idle_.Stop([this] { delete this; });
  }

 private:
  static constexpr std::size_t kChunkBytes = std::size_t{1} << 20;

  // The mesh, when that is what the call streams; nullptr when a worker must build the filled
  // mesh first.
  const TriangleMesh* ReadyGeometry() const {
    const TriangleMesh& mesh = mesh_->mesh->mesh();
    if (!filled_ || !mesh.has_boundary()) return &mesh;  // a closed mesh is its own filling
    return nullptr;
  }

  void WriteNext() override {
    const TriangleMesh& mesh = *geometry_;
    chunk_.Clear();
    if (!header_sent_) {
      v1::MeshUploadHeader* header = chunk_.mutable_header();
      header->set_name(mesh_->name);
      header->mutable_raw()->set_num_vertices(mesh.num_vertices());
      header->mutable_raw()->set_num_faces(mesh.num_faces());
      header_sent_ = true;
    }
    if (next_vertex_ < mesh.num_vertices()) {
      const std::size_t end =
          std::min(mesh.num_vertices(), next_vertex_ + kChunkBytes / sizeof(Vec3));
      google::protobuf::RepeatedField<double>* out = chunk_.mutable_positions();
      out->Reserve(static_cast<int>(3 * (end - next_vertex_)));
      for (std::size_t v = next_vertex_; v < end; ++v) {
        const Vec3& p = mesh.position(static_cast<VertexId>(v));
        out->AddAlreadyReserved(p.x);
        out->AddAlreadyReserved(p.y);
        out->AddAlreadyReserved(p.z);
      }
      next_vertex_ = end;
    } else {
      const std::size_t end =
          std::min(mesh.num_faces(), next_face_ + kChunkBytes / sizeof(Triangle));
      google::protobuf::RepeatedField<std::uint32_t>* out = chunk_.mutable_triangles();
      out->Resize(static_cast<int>(3 * (end - next_face_)), 0);
      std::memcpy(out->mutable_data(), mesh.triangles().data() + next_face_,
                  (end - next_face_) * sizeof(Triangle));
      next_face_ = end;
    }
    WriteChunk(next_vertex_ == mesh.num_vertices() && next_face_ == mesh.num_faces());
  }

  const Clock::time_point start_ = Clock::now();
  std::string mesh_id_;
  MeshRepository::Location location_;  // of an evicted mesh, until a worker has read it back
  const bool filled_;
  std::shared_ptr<const CachedMesh> mesh_;
  std::optional<TriangleMesh> filled_mesh_;
  ResultBudget::Hold filled_held_;          // filled_mesh_'s bytes in the result budget
  const TriangleMesh* geometry_ = nullptr;  // the mesh in mesh_, or filled_mesh_
  bool header_sent_ = false;
  std::size_t next_vertex_ = 0;
  std::size_t next_face_ = 0;
};

}  // namespace

grpc::ServerWriteReactor<v1::MeshChunk>* StartMeshGeometry(ServiceState& state,
                                                           grpc::CallbackServerContext* context,
                                                           const v1::GetMeshInfoRequest& request) {
  return new MeshGeometryReactor(state, context, request);
}

}  // namespace geodesic::service
