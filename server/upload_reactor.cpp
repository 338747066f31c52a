#include "server/upload_reactor.h"

#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>

#include "absl/strings/str_cat.h"
#include "common/mesh_id.h"
#include "core/prepared_mesh.h"
#include "proto/conversions.h"
#include "server/idle_timer.h"
#include "server/mesh_upload.h"
#include "server/reactor_support.h"

namespace geodesic::service {
namespace {

// How an upload whose stream did not end with the client's half-close is finished (no client
// hears it; the request log does).
absl::Status StreamBroke() {
  return absl::CancelledError(
      "the upload stream broke before the client finished it; nothing stored");
}

class UploadMeshReactor final : public grpc::ServerReadReactor<v1::MeshChunk> {
 public:
  UploadMeshReactor(ServiceState& state, grpc::CallbackServerContext* context,
                    v1::MeshInfo* response)
      : state_(state),
        context_(context),
        response_(response),
        cancellation_(context),
        idle_(context, state.config.idle_timeout,
              IdleTimeoutStatus("the upload sent nothing", state.config.idle_timeout),
              &cancellation_),
        upload_(state.config.limits.upload_limits()) {
    ReadNext();
  }

  void OnReadDone(bool ok) override {
    AfterGrpcCallsBack(this);
    idle_.ClientActed();
    if (!ok) {
      // The stream ended: the client's half-close, or a broken call. A broken call reads the
      // same as a half-close here, and OnCancel may not have run yet (a client killed after
      // sending a message that parses on its own, in an upload of undeclared size, was stored).
      if (cancellation_.ShouldStop()) return FinishWith(cancellation_.StopStatus());
      if (absl::Status status = upload_.CheckComplete(); !status.ok()) return FinishWith(status);
      receive_ms_ = MillisecondsSince(start_);
      // So ask the transport: sending the initial metadata fails on a stream it has closed,
      // which it did before reporting the end of a broken stream; after a half-close it succeeds.
      BeforeHandingToGrpc(this);
      StartSendInitialMetadata();
      return;
    }
    if (absl::Status status = upload_.Absorb(chunk_); !status.ok()) return FinishWith(status);
    ReadNext();
  }

  void OnSendInitialMetadataDone(bool ok) override {
    AfterGrpcCallsBack(this);
    if (!ok) return FinishWith(StreamBroke());
    state_.pool->Submit([this] { Build(); });
  }

  void OnCancel() override { cancellation_.CancelFromGrpc(this); }

  void OnDone() override {
    AfterGrpcCallsBack(this);
    RequestLog::Line line = StartCallLine("UploadMesh", context_);
    if (!mesh_id_.empty()) line.Add("mesh", mesh_id_.str());
    if (const std::optional<v1::MeshUploadHeader>& header = upload_.header(); header.has_value()) {
      line.Add("kind", std::string_view(header->has_file() ? "file" : "raw"));
      if (!header->name().empty()) line.Add("name", header->name());
    }
    line.Add("vertices", num_vertices_);
    line.Add("bytes_received", upload_.bytes_received());
    line.Add("already_stored", response_->already_stored());
    line.Add("receive_ms", receive_ms_);
    line.Add("validate_ms", validate_ms_);
    line.Add("prepare_ms", prepare_ms_);
    if (state_.repository.has_store()) line.Add("store_ms", store_ms_);
    WriteCallLine(state_.log, line, start_, status_);
    idle_.Stop([this] { delete this; });
  }

 private:
  // Only the client can complete the read: the idle timeout runs until it does.
  void ReadNext() {
    idle_.WaitForClient();
    BeforeHandingToGrpc(this);
    StartRead(&chunk_);
  }

  // On a worker: validate, hash, deduplicate, prepare and store.
  void Build() {
    if (upload_.is_raw()) {
      // Raw arrays are the canonical arrays already: a mesh stored under their id is this
      // mesh, validated before, so a re-upload skips validation and preparation.
      mesh_id_ = MeshId::OfArrays(upload_.raw_coordinates(), upload_.raw_triangles());
      if (FinishIfStored()) return;
    }
    Clock::time_point phase = Clock::now();
    absl::StatusOr<TriangleMesh> mesh = upload_.BuildMesh();
    validate_ms_ = MillisecondsSince(phase);
    if (!mesh.ok()) return FinishWith(mesh.status());
    num_vertices_ = mesh->num_vertices();
    // A file's counts are known only now; raw uploads were checked against their header.
    if (absl::Status status =
            CheckMeshSize(upload_.limits(), mesh->num_vertices(), mesh->num_faces());
        !status.ok()) {
      return FinishWith(status);
    }
    mesh_id_ = MeshId::Of(*mesh);
    if (FinishIfStored()) return;
    if (cancellation_.ShouldStop()) return FinishWith(cancellation_.StopStatus());
    phase = Clock::now();
    std::shared_ptr<const PreparedMesh> prepared = PreparedMesh::Create(*std::move(mesh));
    prepare_ms_ = MillisecondsSince(phase);
    // The last point before anything is stored: a call cancelled since its stream ended (the
    // client went away) stores nothing.
    if (context_->IsCancelled()) return FinishWith(StreamBroke());
    // Durable before acknowledged (MeshRepository::Put).
    absl::StatusOr<MeshRepository::PutResult> inserted =
        state_.repository.Put(mesh_id_, upload_.header()->name(), std::move(prepared));
    if (!inserted.ok()) return FinishWith(inserted.status());
    store_ms_ = inserted->store_ms;
    *response_ = ToProto(inserted->entry->info);
    response_->set_already_stored(!inserted->inserted);
    // Let go of the entry before the client hears OK: its next call may need the entry to be
    // evictable (a worker still holding it would pin it in the cache).
    inserted->entry.reset();
    state_.uploads.fetch_add(1, std::memory_order_relaxed);
    FinishWith(absl::OkStatus());
  }

  // Answers with the stored entry when mesh_id_ is stored already: in memory, or in the store
  // after an eviction (then it is read back, which is cheaper than writing it again).
  bool FinishIfStored() {
    std::shared_ptr<const CachedMesh> stored = state_.repository.FindStored(mesh_id_);
    if (stored == nullptr) return false;  // stored anew by the caller
    num_vertices_ = stored->info.num_vertices;
    *response_ = ToProto(stored->info);
    response_->set_already_stored(true);
    stored.reset();  // evictable before the client hears OK
    FinishWith(absl::OkStatus());
    return true;
  }

  // Every way an upload ends comes here, once (gRPC takes one Finish per call, and runs OnDone
  // only after it). The slot and the buffers are given back here, not in OnDone: the client
  // hears the status as soon as Finish is called, while a loaded server runs OnDone later, so a
  // client uploading one mesh after another would find its own finished uploads still counted
  // against --max-concurrent-uploads.
  void FinishWith(const absl::Status& status) {
    status_ = status;
    upload_.ReleaseBuffers();
    state_.active_uploads.fetch_sub(1, std::memory_order_relaxed);
    BeforeHandingToGrpc(this);
    Finish(ToGrpcStatus(status));
  }

  ServiceState& state_;
  grpc::CallbackServerContext* const context_;
  v1::MeshInfo* const response_;
  CallCancellation cancellation_;
  IdleTimer idle_;
  const Clock::time_point start_ = Clock::now();

  v1::MeshChunk chunk_;
  MeshUploadAssembler upload_;
  std::size_t num_vertices_ = 0;
  double receive_ms_ = 0;   // until the last chunk arrived
  double validate_ms_ = 0;  // parsing / TriangleMesh::Create
  double prepare_ms_ = 0;   // PreparedMesh::Create (analysis, stencils, hole models)
  double store_ms_ = 0;     // the durable write (--store)
  MeshId mesh_id_;
  absl::Status status_;
};

}  // namespace

grpc::ServerReadReactor<v1::MeshChunk>* StartUploadMesh(ServiceState& state,
                                                        grpc::CallbackServerContext* context,
                                                        v1::MeshInfo* response) {
  return new UploadMeshReactor(state, context, response);
}

}  // namespace geodesic::service
