#include "server/geodesic_service.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstring>
#include <deque>
#include <future>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "core/mesh_io.h"
#include "core/prepared_mesh.h"
#include "proto/conversions.h"
#include "server/auth_token.h"
#include "server/distance_query.h"
#include "server/mesh_id.h"
#include "server/mesh_upload.h"
#include "server/tsan_annotations.h"

namespace geodesic::service {
namespace {

using State = GeodesicServiceImpl::State;
using Clock = std::chrono::steady_clock;

// ThreadSanitizer and the callback API. gRPC runs a reactor's reactions on its own threads and
// our workers call into the reactor from theirs; gRPC orders the two, but inside libgrpc, which
// TSan does not see (Debian's build is not instrumented). Each reactor states those orderings
// with its own address as the token (server/tsan_annotations.h; nothing outside a TSan build):
//  - BeforeHandingToGrpc(this) just before StartRead, StartWrite, StartWriteAndFinish or
//    Finish: gRPC reports a read or write through OnReadDone / OnWriteDone only after the
//    StartRead / StartWrite that began it, and calls OnDone only after Finish;
//  - AfterGrpcCallsBack(this) first thing in OnReadDone, OnWriteDone and OnDone;
//  - BeforeHandingToGrpc(this) at the end of OnCancel: gRPC calls OnDone only after every other
//    reaction of the call, OnCancel included, has returned ("OnDone is called when all
//    operations associated with the RPC have completed and all other reactions have been
//    called"). OnCancel itself acquires nothing: it may run at any time, concurrently with
//    the other reactions and our workers, and touches only an atomic.
// Not covered, because no code of ours runs at those points: the message reads serialization
// makes inside StartWrite (after the release), the parse of a read message on the thread that
// completes it (before OnReadDone), and gRPC's replay on the handler thread of a write or Finish
// started before it bound the reactor. TSan reports those (docs/reliability.md).
// Built against TSan-instrumented gRPC (GEODESIC_TSAN_INSTRUMENTED_GRPC, scripts/sanitize.sh
// thread-service) both do nothing: TSan sees gRPC's own synchronisation there, so the orderings
// stated above are checked rather than assumed.
#ifdef GEODESIC_TSAN_INSTRUMENTED_GRPC
void BeforeHandingToGrpc(const void* reactor) { static_cast<void>(reactor); }
void AfterGrpcCallsBack(const void* reactor) { static_cast<void>(reactor); }
#else
void BeforeHandingToGrpc(const void* reactor) { GEODESIC_TSAN_RELEASE(reactor); }
void AfterGrpcCallsBack(const void* reactor) { GEODESIC_TSAN_ACQUIRE(reactor); }
#endif

double MillisecondsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

// Whether a call should stop: set by OnCancel (client cancelled, connection lost, server
// shutting down past its drain deadline) or by the deadline passing. Polled by the marches.
class CallCancellation {
 public:
  explicit CallCancellation(const grpc::CallbackServerContext* context)
      : deadline_(context->deadline()) {}

  void Cancel() { cancelled_.store(true, std::memory_order_relaxed); }
  bool DeadlinePassed() const { return std::chrono::system_clock::now() >= deadline_; }
  bool ShouldStop() const { return cancelled_.load(std::memory_order_relaxed) || DeadlinePassed(); }
  CancelCallback AsCallback() const {
    return [this] { return ShouldStop(); };
  }
  // The status to finish a stopped call with.
  absl::Status StopStatus() const {
    if (DeadlinePassed())
      return absl::DeadlineExceededError("deadline exceeded; computation stopped");
    return absl::CancelledError("call cancelled; computation stopped");
  }
  // The core reports any stop as Cancelled; say which one it was.
  absl::Status Translate(const absl::Status& status) const {
    if (status.code() == absl::StatusCode::kCancelled) return StopStatus();
    return status;
  }

 private:
  const std::chrono::system_clock::time_point deadline_;
  std::atomic<bool> cancelled_{false};
};

absl::Status CheckMeshId(const std::string& mesh_id) {
  if (mesh_id.empty()) return absl::InvalidArgumentError("mesh_id is empty");
  if (!IsWellFormedMeshId(mesh_id)) {
    return absl::InvalidArgumentError(
        absl::StrCat("mesh_id \"", mesh_id.substr(0, 64),
                     "\" is malformed (expected 32 lower-case hex digits)"));
  }
  return absl::OkStatus();
}

// Puts a prepared mesh in the memory cache (dropping the reference fields of the meshes it
// evicts) and records it in the store's catalogue.
absl::StatusOr<MeshCache::InsertResult> CachePrepared(State& state, const std::string& id,
                                                      const std::string& name,
                                                      std::shared_ptr<const PreparedMesh> mesh) {
  absl::StatusOr<MeshCache::InsertResult> inserted = state.meshes.Insert(id, name, std::move(mesh));
  if (!inserted.ok()) return inserted.status();
  for (const std::string& evicted : inserted->evicted_ids) state.references.EraseMesh(evicted);
  if (state.store != nullptr) state.store->RecordInfo(inserted->entry->info);
  return inserted;
}

// Reads a mesh evicted from memory back from the store and prepares it as its upload did.
absl::StatusOr<std::shared_ptr<const CachedMesh>> ReadBackAndPrepare(State& state,
                                                                     const std::string& mesh_id) {
  absl::StatusOr<StoredMesh> stored = state.store->Read(mesh_id);
  if (!stored.ok() && stored.status().code() == absl::StatusCode::kNotFound) {
    return absl::NotFoundError(absl::StrCat("no mesh with id ", mesh_id, " (deleted)"));
  }
  if (!stored.ok()) {
    return absl::DataLossError(absl::StrCat(
        "mesh ", mesh_id, " is in the store but cannot be read back: ", stored.status().message()));
  }
  absl::StatusOr<MeshCache::InsertResult> inserted =
      CachePrepared(state, mesh_id, stored->name, PreparedMesh::Create(std::move(stored->mesh)));
  if (!inserted.ok()) return inserted.status();
  state.store_reloads.fetch_add(1, std::memory_order_relaxed);
  return inserted->entry;
}

// A mesh evicted from memory comes back from the store on its next use. Reading and preparing
// it takes seconds for a large mesh, so it runs on a worker, never on a gRPC thread; calls that
// need the same mesh meanwhile wait for that one read instead of repeating it.
absl::StatusOr<std::shared_ptr<const CachedMesh>> ReloadFromStore(State& state,
                                                                  const std::string& mesh_id) {
  using Reloaded = absl::StatusOr<std::shared_ptr<const CachedMesh>>;
  std::promise<Reloaded> promise;
  std::shared_future<Reloaded> pending;
  {
    std::lock_guard<std::mutex> lock(state.reloads_mutex);
    // Another call may have brought it back since this one found it missing.
    if (std::shared_ptr<const CachedMesh> mesh = state.meshes.Find(mesh_id)) return mesh;
    const auto it = state.reloads.find(mesh_id);
    if (it != state.reloads.end()) {
      pending = it->second;
    } else {
      state.reloads.emplace(mesh_id, promise.get_future().share());
    }
  }
  if (pending.valid()) return pending.get();
  Reloaded reloaded = ReadBackAndPrepare(state, mesh_id);
  {
    std::lock_guard<std::mutex> lock(state.reloads_mutex);
    state.reloads.erase(mesh_id);
  }
  promise.set_value(reloaded);
  return reloaded;
}

// Where a call's mesh is, decided without reading a file (so on a gRPC thread): `cached` when
// it is in memory, null when it was evicted and the store still holds it.
struct MeshLocation {
  std::string id;
  std::shared_ptr<const CachedMesh> cached;
};

absl::StatusOr<MeshLocation> LocateMesh(State& state, const std::string& mesh_id) {
  if (absl::Status status = CheckMeshId(mesh_id); !status.ok()) return status;
  MeshLocation location{mesh_id, state.meshes.Find(mesh_id)};
  if (location.cached != nullptr || (state.store != nullptr && state.store->Contains(mesh_id))) {
    return location;
  }
  return absl::NotFoundError(absl::StrCat(
      "no mesh with id ", mesh_id,
      state.store != nullptr ? " (never uploaded, or deleted)"
                             : " (never uploaded, deleted, or evicted from the cache)"));
}

// On a worker: the located mesh, read back from the store when it was evicted.
absl::StatusOr<std::shared_ptr<const CachedMesh>> TakeMesh(State& state, MeshLocation& location) {
  if (location.cached != nullptr) return std::move(location.cached);
  return ReloadFromStore(state, location.id);
}

// A DistanceRequest checked and converted; everything that can be decided without the mesh
// data or a march is decided here, on the gRPC thread, so bad requests never queue.
struct ParsedDistanceRequest {
  MeshLocation mesh;
  DistanceParams params;
  std::uint32_t values_per_chunk = 0;
};

absl::StatusOr<ParsedDistanceRequest> ParseDistanceRequest(State& state,
                                                           const v1::DistanceRequest& request) {
  const ServiceLimits& limits = state.config.limits;
  ParsedDistanceRequest parsed;
  if (static_cast<std::size_t>(request.sources_size()) > limits.max_sources) {
    return absl::ResourceExhaustedError(absl::StrCat("request has ", request.sources_size(),
                                                     " sources; the server accepts at most ",
                                                     limits.max_sources, " (--max-sources)"));
  }
  absl::StatusOr<std::vector<SurfacePoint>> sources = SourcesFromProto(request.sources());
  if (!sources.ok()) return sources.status();
  parsed.params.sources = *std::move(sources);
  absl::StatusOr<DistanceMethod> method = FromProto(request.method());
  if (!method.ok()) return method.status();
  parsed.params.method = *method;
  if (request.has_lambda()) parsed.params.lambda = request.lambda();
  if (request.has_max_distance()) parsed.params.max_distance = request.max_distance();
  parsed.params.return_shadow = request.return_shadow();
  if (absl::Status status = ValidateDistanceParams(parsed.params); !status.ok()) return status;

  parsed.values_per_chunk = request.values_per_chunk() == 0 ? limits.default_values_per_chunk
                                                            : request.values_per_chunk();
  if (parsed.values_per_chunk > limits.max_values_per_chunk) {
    return absl::InvalidArgumentError(absl::StrCat("values_per_chunk ", parsed.values_per_chunk,
                                                   " exceeds the limit of ",
                                                   limits.max_values_per_chunk));
  }
  absl::StatusOr<MeshLocation> mesh = LocateMesh(state, request.mesh_id());
  if (!mesh.ok()) return mesh.status();
  parsed.mesh = *std::move(mesh);
  return parsed;
}

// On a worker: answers a parsed request, reading its mesh back from the store first if it was
// evicted. The outcome owns (or shares) its values, so the mesh is let go of before returning:
// it may be evicted while the values are streamed.
absl::StatusOr<DistanceOutcome> Compute(State& state, ParsedDistanceRequest& request,
                                        const CallCancellation& cancellation) {
  absl::StatusOr<std::shared_ptr<const CachedMesh>> mesh = TakeMesh(state, request.mesh);
  if (!mesh.ok()) return mesh.status();
  state.computes.fetch_add(1, std::memory_order_relaxed);
  // A query that is the first to need a hole's crossing table builds it on its own worker's
  // thread plus the workers idle right now, so that first queries arriving together share the
  // cores instead of starting --workers threads each.
  const int table_threads = 1 + state.pool->idle_threads();
  return RunDistanceQuery(**mesh, state.meshes, state.references, request.params,
                          cancellation.AsCallback(), table_threads);
}

// Fills `chunk` with values [offset, offset + count) of the outcome, plus the summary for the
// first chunk. Returns the offset after the chunk.
std::size_t FillDistanceChunk(const DistanceOutcome& outcome, const DistanceParams& params,
                              double queue_ms, std::size_t offset, std::size_t count,
                              v1::DistanceChunk* chunk) {
  chunk->Clear();
  const std::span<const double> distance = outcome.distance();
  const std::span<const std::uint8_t> shadow = outcome.shadow();
  if (offset == 0) {
    v1::DistanceSummary* summary = chunk->mutable_summary();
    summary->set_num_vertices(distance.size());
    summary->set_unreached_count(outcome.unreached_count);
    summary->set_shadow_count(outcome.shadow_count);
    summary->set_corrected_count(outcome.corrected_count);
    summary->set_reference_cache_hit(outcome.reference_cache_hit);
    summary->set_compute_ms(outcome.compute_ms);
    summary->set_queue_ms(queue_ms);
    summary->set_method(ToProto(params.method));
    summary->set_has_shadow(!shadow.empty());
  }
  const std::size_t end = std::min(distance.size(), offset + count);
  chunk->set_offset(offset);
  google::protobuf::RepeatedField<double>* values = chunk->mutable_values();
  values->Resize(static_cast<int>(end - offset), 0.0);
  std::memcpy(values->mutable_data(), distance.data() + offset, (end - offset) * sizeof(double));
  if (!shadow.empty()) {
    chunk->set_shadow(reinterpret_cast<const char*>(shadow.data() + offset), end - offset);
  }
  return end;
}

// ---------------------------------------------------------------------------------------------
// UploadMesh

class UploadMeshReactor final : public grpc::ServerReadReactor<v1::MeshChunk> {
 public:
  UploadMeshReactor(State& state, grpc::CallbackServerContext* context, v1::MeshInfo* response)
      : state_(state),
        context_(context),
        response_(response),
        cancellation_(context),
        upload_(state.config.limits.upload_limits()) {
    BeforeHandingToGrpc(this);
    StartRead(&chunk_);
  }

  void OnReadDone(bool ok) override {
    AfterGrpcCallsBack(this);
    if (!ok) {
      // End of the client's stream (or a broken call: then OnCancel has fired).
      if (cancellation_.ShouldStop()) return FinishWith(cancellation_.StopStatus());
      if (absl::Status status = upload_.CheckComplete(); !status.ok()) return FinishWith(status);
      receive_ms_ = MillisecondsSince(start_);
      state_.pool->Submit([this] { Build(); });
      return;
    }
    if (absl::Status status = upload_.Absorb(chunk_); !status.ok()) return FinishWith(status);
    BeforeHandingToGrpc(this);
    StartRead(&chunk_);
  }

  void OnCancel() override {
    cancellation_.Cancel();
    BeforeHandingToGrpc(this);
  }

  void OnDone() override {
    AfterGrpcCallsBack(this);
    RequestLog::Line line("rpc", "UploadMesh");
    line.Add("peer", context_->peer());
    if (!mesh_id_.empty()) line.Add("mesh", mesh_id_);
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
    if (state_.store != nullptr) line.Add("store_ms", store_ms_);
    line.Add("ms", MillisecondsSince(start_));
    line.Status(status_);
    state_.log->Write(line);
    state_.active_uploads.fetch_sub(1, std::memory_order_relaxed);
    delete this;
  }

 private:
  // On a worker: validate, hash, deduplicate, prepare and store.
  void Build() {
    if (upload_.is_raw()) {
      // Raw arrays are the canonical arrays already: a mesh stored under their id is this
      // mesh, validated before, so a re-upload skips validation and preparation.
      mesh_id_ = ComputeMeshIdOfArrays(upload_.raw_coordinates(), upload_.raw_triangles());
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
    mesh_id_ = ComputeMeshId(*mesh);
    if (FinishIfStored()) return;
    if (cancellation_.ShouldStop()) return FinishWith(cancellation_.StopStatus());
    phase = Clock::now();
    std::shared_ptr<const PreparedMesh> prepared = PreparedMesh::Create(*std::move(mesh));
    prepare_ms_ = MillisecondsSince(phase);
    // Durable before acknowledged: the file is on disk before the mesh can be used or the
    // client hears OK.
    bool newly_stored = false;
    if (state_.store != nullptr) {
      phase = Clock::now();
      absl::StatusOr<bool> written =
          state_.store->Write(mesh_id_, upload_.header()->name(), prepared->mesh());
      store_ms_ = MillisecondsSince(phase);
      if (!written.ok()) {
        return FinishWith(absl::UnavailableError(
            absl::StrCat("the mesh could not be stored durably: ", written.status().message())));
      }
      newly_stored = *written;
    }
    absl::StatusOr<MeshCache::InsertResult> inserted =
        CachePrepared(state_, mesh_id_, upload_.header()->name(), std::move(prepared));
    if (!inserted.ok()) {
      // Not acknowledged, so not kept; a file that was there before stays (it was acknowledged).
      if (newly_stored) (void)state_.store->Remove(mesh_id_);
      return FinishWith(inserted.status());
    }
    *response_ = inserted->entry->info;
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
    std::shared_ptr<const CachedMesh> stored = state_.meshes.Find(mesh_id_);
    if (stored == nullptr && state_.store != nullptr && state_.store->Contains(mesh_id_)) {
      absl::StatusOr<std::shared_ptr<const CachedMesh>> reloaded =
          ReloadFromStore(state_, mesh_id_);
      if (reloaded.ok()) stored = *std::move(reloaded);  // otherwise: stored anew below
    }
    if (stored == nullptr) return false;
    num_vertices_ = stored->info.num_vertices();
    *response_ = stored->info;
    response_->set_already_stored(true);
    stored.reset();  // evictable before the client hears OK
    FinishWith(absl::OkStatus());
    return true;
  }

  void FinishWith(const absl::Status& status) {
    status_ = status;
    BeforeHandingToGrpc(this);
    Finish(ToGrpcStatus(status));
  }

  State& state_;
  grpc::CallbackServerContext* const context_;
  v1::MeshInfo* const response_;
  CallCancellation cancellation_;
  const Clock::time_point start_ = Clock::now();

  v1::MeshChunk chunk_;
  MeshUploadAssembler upload_;
  std::size_t num_vertices_ = 0;
  double receive_ms_ = 0;   // until the last chunk arrived
  double validate_ms_ = 0;  // parsing / TriangleMesh::Create
  double prepare_ms_ = 0;   // PreparedMesh::Create (analysis, stencils, hole models)
  double store_ms_ = 0;     // the durable write (--store)
  std::string mesh_id_;
  absl::Status status_;
};

// ---------------------------------------------------------------------------------------------
// A server-streaming reactor that sends chunk_ repeatedly and remembers how the call ended, for
// its request log line.

template <typename Chunk>
class StreamingWriteReactor : public grpc::ServerWriteReactor<Chunk> {
 protected:
  // Sends chunk_; after the last one the call finishes with OK.
  void WriteChunk(bool last) {
    if (last) {
      status_ = absl::OkStatus();
      finished_ = true;
      BeforeHandingToGrpc(this);
      this->StartWriteAndFinish(&chunk_, grpc::WriteOptions(), grpc::Status::OK);
    } else {
      BeforeHandingToGrpc(this);
      this->StartWrite(&chunk_);
    }
  }

  void FinishWith(const absl::Status& status) {
    status_ = status;
    finished_ = true;
    BeforeHandingToGrpc(this);
    this->Finish(ToGrpcStatus(status));
  }

  Chunk chunk_;
  bool finished_ = false;
  absl::Status status_;
};

// ---------------------------------------------------------------------------------------------
// ComputeDistance

class ComputeDistanceReactor final : public StreamingWriteReactor<v1::DistanceChunk> {
 public:
  ComputeDistanceReactor(State& state, grpc::CallbackServerContext* context,
                         const v1::DistanceRequest& request)
      : state_(state), context_(context), cancellation_(context) {
    mesh_id_ = request.mesh_id().substr(0, 64);
    num_sources_ = static_cast<std::size_t>(request.sources_size());
    absl::StatusOr<ParsedDistanceRequest> parsed = ParseDistanceRequest(state_, request);
    if (!parsed.ok()) {
      FinishWith(parsed.status());
      return;
    }
    request_ = *std::move(parsed);
    state_.pool->Submit([this] { Run(); });
  }

  void OnWriteDone(bool ok) override {
    AfterGrpcCallsBack(this);
    if (finished_) return;
    if (!ok) {
      // The stream broke: the client went away or the call was cancelled.
      FinishWith(cancellation_.ShouldStop()
                     ? cancellation_.StopStatus()
                     : absl::CancelledError("the client stopped reading the stream"));
      return;
    }
    WriteNext();
  }

  void OnCancel() override {
    cancellation_.Cancel();
    BeforeHandingToGrpc(this);
  }

  void OnDone() override {
    AfterGrpcCallsBack(this);
    RequestLog::Line line("rpc", "ComputeDistance");
    line.Add("peer", context_->peer());
    line.Add("mesh", mesh_id_);
    line.Add("sources", num_sources_);
    line.Add("method", MethodName(request_.params.method));
    if (outcome_.has_value()) {
      line.Add("cache_hit", outcome_->reference_cache_hit);
      line.Add("compute_ms", outcome_->compute_ms);
    }
    line.Add("queue_ms", queue_ms_);
    line.Add("ms", MillisecondsSince(start_));
    line.Status(status_);
    state_.log->Write(line);
    delete this;
  }

 private:
  // On a worker.
  void Run() {
    queue_ms_ = MillisecondsSince(start_);
    if (cancellation_.ShouldStop()) return FinishWith(cancellation_.StopStatus());
    absl::StatusOr<DistanceOutcome> outcome = Compute(state_, request_, cancellation_);
    if (!outcome.ok()) return FinishWith(cancellation_.Translate(outcome.status()));
    outcome_ = *std::move(outcome);
    WriteNext();
  }

  void WriteNext() {
    next_offset_ = FillDistanceChunk(*outcome_, request_.params, queue_ms_, next_offset_,
                                     request_.values_per_chunk, &chunk_);
    WriteChunk(next_offset_ == outcome_->distance().size());
  }

  State& state_;
  grpc::CallbackServerContext* const context_;
  CallCancellation cancellation_;
  const Clock::time_point start_ = Clock::now();
  std::string mesh_id_;
  std::size_t num_sources_ = 0;

  ParsedDistanceRequest request_;
  std::optional<DistanceOutcome> outcome_;
  double queue_ms_ = 0;
  std::size_t next_offset_ = 0;
};

// ---------------------------------------------------------------------------------------------
// GetMeshGeometry: copying out of the immutable mesh is cheap, so it streams from gRPC's
// threads; only a mesh evicted from memory goes through a worker first, to be read back.

class MeshGeometryReactor final : public StreamingWriteReactor<v1::MeshChunk> {
 public:
  MeshGeometryReactor(State& state, grpc::CallbackServerContext* context,
                      const v1::GetMeshInfoRequest& request)
      : state_(state), context_(context), mesh_id_(request.mesh_id().substr(0, 64)) {
    absl::StatusOr<MeshLocation> location = LocateMesh(state_, request.mesh_id());
    if (!location.ok()) {
      FinishWith(location.status());
      return;
    }
    if (location->cached != nullptr) {
      mesh_ = std::move(location->cached);
      WriteNext();
      return;
    }
    location_ = *std::move(location);
    state_.pool->Submit([this] {
      absl::StatusOr<std::shared_ptr<const CachedMesh>> mesh = TakeMesh(state_, location_);
      if (!mesh.ok()) return FinishWith(mesh.status());
      mesh_ = *std::move(mesh);
      WriteNext();
    });
  }

  void OnWriteDone(bool ok) override {
    AfterGrpcCallsBack(this);
    if (finished_) return;
    if (!ok) return FinishWith(absl::CancelledError("the client stopped reading the stream"));
    WriteNext();
  }

  void OnDone() override {
    AfterGrpcCallsBack(this);
    RequestLog::Line line("rpc", "GetMeshGeometry");
    line.Add("peer", context_->peer());
    line.Add("mesh", mesh_id_);
    line.Add("ms", MillisecondsSince(start_));
    line.Status(status_);
    state_.log->Write(line);
    delete this;
  }

 private:
  static constexpr std::size_t kChunkBytes = std::size_t{1} << 20;

  void WriteNext() {
    const TriangleMesh& mesh = mesh_->mesh->mesh();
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

  State& state_;
  grpc::CallbackServerContext* const context_;
  const Clock::time_point start_ = Clock::now();
  std::string mesh_id_;
  MeshLocation location_;  // of an evicted mesh, until a worker has read it back
  std::shared_ptr<const CachedMesh> mesh_;
  bool header_sent_ = false;
  std::size_t next_vertex_ = 0;
  std::size_t next_face_ = 0;
};

// ---------------------------------------------------------------------------------------------
// BatchCompute

class BatchComputeReactor final : public grpc::ServerWriteReactor<v1::BatchComputeChunk> {
 public:
  BatchComputeReactor(State& state, grpc::CallbackServerContext* context,
                      const v1::BatchComputeRequest& request)
      : state_(state), context_(context), cancellation_(context) {
    const std::size_t n = static_cast<std::size_t>(request.requests_size());
    num_requests_ = n;
    if (n == 0) {
      FinishNow(absl::InvalidArgumentError("batch has no requests"));
      return;
    }
    if (n > state_.config.limits.max_batch_requests) {
      FinishNow(absl::ResourceExhaustedError(
          absl::StrCat("batch has ", n, " requests; the server accepts at most ",
                       state_.config.limits.max_batch_requests)));
      return;
    }
    items_.resize(n);
    std::vector<std::size_t> to_run;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      remaining_ = n;
      for (std::size_t i = 0; i < n; ++i) {
        absl::StatusOr<ParsedDistanceRequest> parsed =
            ParseDistanceRequest(state_, request.requests(static_cast<int>(i)));
        if (!parsed.ok()) {
          items_[i].status = parsed.status();
          ready_.push_back(i);
        } else {
          items_[i].request = *std::move(parsed);
          to_run.push_back(i);
        }
      }
      tasks_outstanding_ = to_run.size();
    }
    for (std::size_t i : to_run) state_.pool->Submit([this, i] { Run(i); });
    Pump();
  }

  void OnWriteDone(bool ok) override {
    AfterGrpcCallsBack(this);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      writing_ = false;
      if (!ok && !failed_.has_value()) {
        failed_ = cancellation_.ShouldStop()
                      ? cancellation_.StopStatus()
                      : absl::CancelledError("the client stopped reading the stream");
        cancellation_.Cancel();  // stop the items still computing
      }
    }
    Pump();
  }

  void OnCancel() override {
    cancellation_.Cancel();
    BeforeHandingToGrpc(this);
  }

  void OnDone() override {
    AfterGrpcCallsBack(this);
    RequestLog::Line line("rpc", "BatchCompute");
    line.Add("peer", context_->peer());
    line.Add("requests", num_requests_);
    line.Add("failed_requests", failed_items_);
    line.Add("ms", MillisecondsSince(start_));
    line.Status(status_);
    state_.log->Write(line);
    delete this;
  }

 private:
  struct Item {
    ParsedDistanceRequest request;
    absl::Status status;
    std::optional<DistanceOutcome> outcome;
    double queue_ms = 0;
    std::size_t next_offset = 0;
  };

  // On a worker. Items run independently; a stop request ends each at its next poll.
  void Run(std::size_t i) {
    Item& item = items_[i];
    item.queue_ms = MillisecondsSince(start_);
    if (cancellation_.ShouldStop()) {
      item.status = cancellation_.StopStatus();
    } else {
      absl::StatusOr<DistanceOutcome> outcome = Compute(state_, item.request, cancellation_);
      if (outcome.ok()) {
        item.outcome = *std::move(outcome);
      } else {
        item.status = cancellation_.Translate(outcome.status());
      }
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      ready_.push_back(i);
      --tasks_outstanding_;
    }
    Pump();
  }

  // Starts the next write, or finishes the call, if that is due. Decisions are made under the
  // lock; gRPC is called outside it.
  void Pump() {
    enum class Action { kNone, kWrite, kFinish } action = Action::kNone;
    absl::Status finish_status;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (writing_ || finished_) return;
      if (failed_.has_value()) {
        // Finish only once no worker task can touch the reactor any more.
        if (tasks_outstanding_ == 0) {
          action = Action::kFinish;
          finish_status = *failed_;
        }
      } else if (!ready_.empty()) {
        FillNextChunkLocked();
        writing_ = true;
        action = Action::kWrite;
      } else if (remaining_ == 0) {
        action = Action::kFinish;
      }
      if (action == Action::kFinish) {
        finished_ = true;
        status_ = finish_status;
      }
    }
    if (action == Action::kNone) return;
    BeforeHandingToGrpc(this);
    if (action == Action::kWrite) StartWrite(&chunk_);
    if (action == Action::kFinish) Finish(ToGrpcStatus(finish_status));
  }

  void FillNextChunkLocked() {
    const std::size_t i = ready_.front();
    Item& item = items_[i];
    chunk_.Clear();
    chunk_.set_request_index(static_cast<std::uint32_t>(i));
    bool done = true;
    if (item.outcome.has_value()) {
      item.next_offset =
          FillDistanceChunk(*item.outcome, item.request.params, item.queue_ms, item.next_offset,
                            item.request.values_per_chunk, chunk_.mutable_chunk());
      done = item.next_offset == item.outcome->distance().size();
    } else {
      ++failed_items_;
    }
    if (done) {
      chunk_.set_done(true);
      chunk_.set_status_code(static_cast<int>(item.status.code()));
      chunk_.set_status_message(std::string(item.status.message()));
      item.outcome.reset();  // its values are in chunk_ or already sent
      ready_.pop_front();
      --remaining_;
    }
  }

  void FinishNow(const absl::Status& status) {
    finished_ = true;
    status_ = status;
    BeforeHandingToGrpc(this);
    Finish(ToGrpcStatus(status));
  }

  State& state_;
  grpc::CallbackServerContext* const context_;
  CallCancellation cancellation_;
  const Clock::time_point start_ = Clock::now();
  std::size_t num_requests_ = 0;

  std::vector<Item> items_;  // sized once; each item touched by one task, then under the lock
  std::mutex mutex_;
  std::deque<std::size_t> ready_;  // items computed (or failed) and not fully written
  std::size_t remaining_ = 0;      // items not fully written
  std::size_t tasks_outstanding_ = 0;
  std::size_t failed_items_ = 0;
  bool writing_ = false;
  bool finished_ = false;
  std::optional<absl::Status> failed_;
  v1::BatchComputeChunk chunk_;
  absl::Status status_;
};

// ---------------------------------------------------------------------------------------------
// Admission: the checks every call passes before its handler does any work.

// OK when the server needs no token or the call carries the right one. The token is compared
// in constant time and never copied into a message or a log line.
absl::Status Authenticate(const State& state, const grpc::CallbackServerContext* context) {
  if (state.config.auth_token.empty()) return absl::OkStatus();
  const auto& metadata = context->client_metadata();
  const auto it = metadata.find(kAuthorizationMetadataKey);
  std::optional<std::string_view> authorization;
  if (it != metadata.end()) authorization = std::string_view(it->second.data(), it->second.size());
  return CheckBearerAuthorization(authorization, state.config.auth_token);
}

// A streaming call refused before its handler ran: finishes at once and logs one line.
template <typename Reactor>
class RefusedCall final : public Reactor {
 public:
  RefusedCall(State& state, grpc::CallbackServerContext* context, std::string_view rpc,
              const absl::Status& status)
      : state_(state), context_(context), rpc_(rpc), status_(status) {
    BeforeHandingToGrpc(this);
    this->Finish(ToGrpcStatus(status));
  }

  void OnDone() override {
    AfterGrpcCallsBack(this);
    RequestLog::Line line("rpc", rpc_);
    line.Add("peer", context_->peer());
    line.Status(status_);
    state_.log->Write(line);
    delete this;
  }

 private:
  State& state_;
  grpc::CallbackServerContext* const context_;
  const std::string rpc_;
  const absl::Status status_;
};

// ---------------------------------------------------------------------------------------------
// Unary calls: quick lookups answered on the gRPC thread.

void FinishUnary(State& state, grpc::CallbackServerContext* context, std::string_view rpc,
                 std::string_view mesh_id, Clock::time_point start, const absl::Status& status) {
  RequestLog::Line line("rpc", rpc);
  line.Add("peer", context->peer());
  if (!mesh_id.empty()) line.Add("mesh", mesh_id.substr(0, 64));
  line.Add("ms", MillisecondsSince(start));
  line.Status(status);
  state.log->Write(line);
  context->DefaultReactor()->Finish(ToGrpcStatus(status));
}

}  // namespace

GeodesicServiceImpl::GeodesicServiceImpl(const ServiceConfig& config, WorkerPool* pool,
                                         RequestLog* log, MeshStore* store)
    : state_{config,
             pool,
             log,
             MeshCache(config.cache_bytes),
             ReferenceFieldCache(config.reference_cache_bytes),
             store} {}

StoreLoadReport GeodesicServiceImpl::LoadStore(RequestLog* events) {
  StoreLoadReport report;
  if (state_.store == nullptr) return report;
  const Clock::time_point start = Clock::now();
  report.temp_files_removed = state_.store->temp_files_removed();
  state_.store->LoadAll(
      [&](StoredMesh stored) {
        absl::StatusOr<MeshCache::InsertResult> inserted = CachePrepared(
            state_, stored.id, stored.name, PreparedMesh::Create(std::move(stored.mesh)));
        if (!inserted.ok()) {
          ++report.skipped;
          events->Write(RequestLog::Line("event", "store_skip")
                            .Add("file", absl::StrCat(stored.id, MeshStore::kSuffix))
                            .Add("reason", std::string(inserted.status().message())));
          return;
        }
        ++report.loaded;
      },
      [&](const SkippedStoreFile& skipped) {
        ++report.skipped;
        events->Write(RequestLog::Line("event", "store_skip")
                          .Add("file", skipped.file)
                          .Add("reason", skipped.reason));
      });
  report.ms = MillisecondsSince(start);
  return report;
}

grpc::ServerReadReactor<v1::MeshChunk>* GeodesicServiceImpl::UploadMesh(
    grpc::CallbackServerContext* context, v1::MeshInfo* response) {
  using Refused = RefusedCall<grpc::ServerReadReactor<v1::MeshChunk>>;
  if (absl::Status status = Authenticate(state_, context); !status.ok()) {
    return new Refused(state_, context, "UploadMesh", status);
  }
  // Counted here and released in the reactor's OnDone, so the limit covers receiving and
  // preparing alike.
  const std::size_t limit = state_.config.limits.max_concurrent_uploads;
  if (state_.active_uploads.fetch_add(1, std::memory_order_relaxed) >= limit) {
    state_.active_uploads.fetch_sub(1, std::memory_order_relaxed);
    return new Refused(state_, context, "UploadMesh",
                       absl::ResourceExhaustedError(absl::StrCat(
                           "the server is receiving its limit of ", limit,
                           " concurrent uploads (--max-concurrent-uploads); retry later")));
  }
  return new UploadMeshReactor(state_, context, response);
}

grpc::ServerUnaryReactor* GeodesicServiceImpl::GetMeshInfo(grpc::CallbackServerContext* context,
                                                           const v1::GetMeshInfoRequest* request,
                                                           v1::MeshInfo* response) {
  const Clock::time_point start = Clock::now();
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  if (absl::Status status = Authenticate(state_, context); !status.ok()) {
    FinishUnary(state_, context, "GetMeshInfo", "", start, status);
    return reactor;
  }
  // An evicted mesh is answered from the store's record of it: no file is read on this thread.
  absl::StatusOr<MeshLocation> location = LocateMesh(state_, request->mesh_id());
  absl::Status status = location.status();
  if (location.ok() && location->cached != nullptr) {
    *response = location->cached->info;
  } else if (location.ok()) {
    std::optional<v1::MeshInfo> stored = state_.store->Info(location->id);
    if (stored.has_value()) {
      *response = *std::move(stored);
    } else {
      status = absl::NotFoundError(absl::StrCat("no mesh with id ", location->id, " (deleted)"));
    }
  }
  FinishUnary(state_, context, "GetMeshInfo", request->mesh_id(), start, status);
  return reactor;
}

grpc::ServerUnaryReactor* GeodesicServiceImpl::ListMeshes(grpc::CallbackServerContext* context,
                                                          const v1::ListMeshesRequest* /*request*/,
                                                          v1::ListMeshesResponse* response) {
  const Clock::time_point start = Clock::now();
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  if (absl::Status status = Authenticate(state_, context); !status.ok()) {
    FinishUnary(state_, context, "ListMeshes", "", start, status);
    return reactor;
  }
  std::set<std::string> listed;
  for (const std::shared_ptr<const CachedMesh>& entry : state_.meshes.List()) {
    *response->add_meshes() = entry->info;
    listed.insert(entry->id);
  }
  // Meshes evicted from memory but kept in the store are still available: listed after the
  // cached ones, in id order.
  if (state_.store != nullptr) {
    for (const v1::MeshInfo& info : state_.store->Infos()) {
      if (!listed.contains(info.mesh_id())) *response->add_meshes() = info;
    }
  }
  response->set_cache_bytes_used(state_.meshes.bytes_used());
  response->set_cache_bytes_budget(state_.meshes.budget_bytes());
  FinishUnary(state_, context, "ListMeshes", "", start, absl::OkStatus());
  return reactor;
}

grpc::ServerUnaryReactor* GeodesicServiceImpl::DeleteMesh(grpc::CallbackServerContext* context,
                                                          const v1::DeleteMeshRequest* request,
                                                          v1::DeleteMeshResponse* response) {
  const Clock::time_point start = Clock::now();
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  if (absl::Status status = Authenticate(state_, context); !status.ok()) {
    FinishUnary(state_, context, "DeleteMesh", "", start, status);
    return reactor;
  }
  absl::Status status = CheckMeshId(request->mesh_id());
  if (status.ok()) {
    const std::optional<std::size_t> freed = state_.meshes.Erase(request->mesh_id());
    state_.references.EraseMesh(request->mesh_id());
    bool removed_file = false;
    if (state_.store != nullptr) {
      absl::StatusOr<bool> removed = state_.store->Remove(request->mesh_id());
      if (!removed.ok()) {
        status = absl::InternalError(
            absl::StrCat("the mesh's file could not be removed: ", removed.status().message()));
      } else {
        removed_file = *removed;
      }
    }
    if (status.ok() && !freed.has_value() && !removed_file) {
      status = absl::NotFoundError(absl::StrCat("no mesh with id ", request->mesh_id()));
    }
    if (status.ok()) response->set_freed_bytes(freed.value_or(0));
  }
  FinishUnary(state_, context, "DeleteMesh", request->mesh_id(), start, status);
  return reactor;
}

grpc::ServerWriteReactor<v1::MeshChunk>* GeodesicServiceImpl::GetMeshGeometry(
    grpc::CallbackServerContext* context, const v1::GetMeshInfoRequest* request) {
  if (absl::Status status = Authenticate(state_, context); !status.ok()) {
    return new RefusedCall<grpc::ServerWriteReactor<v1::MeshChunk>>(state_, context,
                                                                    "GetMeshGeometry", status);
  }
  return new MeshGeometryReactor(state_, context, *request);
}

grpc::ServerWriteReactor<v1::DistanceChunk>* GeodesicServiceImpl::ComputeDistance(
    grpc::CallbackServerContext* context, const v1::DistanceRequest* request) {
  if (absl::Status status = Authenticate(state_, context); !status.ok()) {
    return new RefusedCall<grpc::ServerWriteReactor<v1::DistanceChunk>>(state_, context,
                                                                        "ComputeDistance", status);
  }
  return new ComputeDistanceReactor(state_, context, *request);
}

grpc::ServerWriteReactor<v1::BatchComputeChunk>* GeodesicServiceImpl::BatchCompute(
    grpc::CallbackServerContext* context, const v1::BatchComputeRequest* request) {
  if (absl::Status status = Authenticate(state_, context); !status.ok()) {
    return new RefusedCall<grpc::ServerWriteReactor<v1::BatchComputeChunk>>(state_, context,
                                                                            "BatchCompute", status);
  }
  return new BatchComputeReactor(state_, context, *request);
}

ServiceStats GeodesicServiceImpl::stats() const {
  ServiceStats stats;
  stats.uploads = state_.uploads.load();
  stats.store_reloads = state_.store_reloads.load();
  stats.active_uploads = state_.active_uploads.load();
  stats.computes = state_.computes.load();
  stats.meshes = state_.meshes.size();
  stats.mesh_cache_bytes = state_.meshes.bytes_used();
  stats.reference_cache = state_.references.stats();
  return stats;
}

}  // namespace geodesic::service
