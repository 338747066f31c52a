// The geodesic.v1.GeodesicService implementation on gRPC's callback API.
//
// Handlers run on gRPC's threads and only parse, look up and stream; every mesh build and every
// march is handed to the WorkerPool, and the reactor is finished from the worker task. Client
// cancellation and deadlines flip a flag that the marches poll every kCancelPollInterval steps
// (core/cancellation.h), so they stop within a few milliseconds.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <future>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "geodesic/v1/geodesic.grpc.pb.h"
#include "server/mesh_cache.h"
#include "server/mesh_store.h"
#include "server/mesh_upload.h"
#include "server/reference_cache.h"
#include "server/request_log.h"
#include "server/worker_pool.h"

namespace geodesic::service {

// Request limits; exceeding one is RESOURCE_EXHAUSTED with the limit in the message. The
// defaults keep one request within a few GiB of server memory (a prepared 10M-vertex mesh
// takes about 3.3 GiB) and are raised by the geodesic-server flags of the same names.
struct ServiceLimits {
  UploadLimits upload_limits() const {
    return {.max_mesh_vertices = max_mesh_vertices,
            .max_mesh_faces = max_mesh_faces,
            .max_file_bytes = max_file_bytes};
  }
  // What one upload may carry; the defaults are UploadLimits' (server/mesh_upload.h).
  std::uint64_t max_mesh_vertices = UploadLimits{}.max_mesh_vertices;  // --max-vertices
  std::uint64_t max_mesh_faces = UploadLimits{}.max_mesh_faces;        // --max-faces
  std::uint64_t max_file_bytes = UploadLimits{}.max_file_bytes;
  std::size_t max_sources = 100'000;  // --max-sources, per request (and per batch item)
  std::size_t max_batch_requests = 1024;
  // Uploads being received or prepared at once (--max-concurrent-uploads): each holds its whole
  // mesh in memory until it is stored, so this bounds upload memory. One more is refused at once.
  std::size_t max_concurrent_uploads = 4;
  // Distance values per streamed chunk when the request leaves it at 0 (1 MiB of doubles), and
  // the largest a request may ask for (keeps every message under gRPC's default 4 MiB limit).
  std::uint32_t default_values_per_chunk = 131072;
  std::uint32_t max_values_per_chunk = 393216;
};

struct ServiceConfig {
  std::size_t cache_bytes = std::size_t{4} << 30;            // mesh cache budget
  std::size_t reference_cache_bytes = std::size_t{1} << 30;  // reference-field cache budget
  ServiceLimits limits;
  // When not empty, every GeodesicService call must carry "authorization: Bearer <token>"
  // with this token, or it fails with UNAUTHENTICATED (health and reflection stay open).
  std::string auth_token;
};

// What loading the store at start-up found.
struct StoreLoadReport {
  std::size_t loaded = 0;   // meshes read, validated, prepared and listed
  std::size_t skipped = 0;  // files that were not (each with one log line)
  std::size_t temp_files_removed = 0;
  double ms = 0;
};

// Counters for tests and the health of a running server.
struct ServiceStats {
  std::uint64_t uploads = 0;
  std::uint64_t store_reloads = 0;  // meshes read back from the store after an eviction
  std::size_t active_uploads = 0;   // uploads being received or prepared now
  std::uint64_t computes = 0;       // distance computations run (batch items included)
  std::size_t meshes = 0;
  std::size_t mesh_cache_bytes = 0;
  ReferenceCacheStats reference_cache;
};

class GeodesicServiceImpl final : public v1::GeodesicService::CallbackService {
 public:
  // `pool`, `log` and `store` must outlive the service and every call it serves. With a store,
  // every upload is written to it before it is acknowledged, deleting a mesh removes its file,
  // and a mesh evicted from the memory cache is read back from it on its next use.
  GeodesicServiceImpl(const ServiceConfig& config, WorkerPool* pool, RequestLog* log,
                      MeshStore* store = nullptr);

  // Reads every mesh of the store into the cache (as an upload would prepare it; past the cache
  // budget the least recently loaded stay on disk only). Each file that cannot be loaded is
  // skipped with one line on `events`. Call before serving.
  StoreLoadReport LoadStore(RequestLog* events);

  grpc::ServerReadReactor<v1::MeshChunk>* UploadMesh(grpc::CallbackServerContext* context,
                                                     v1::MeshInfo* response) override;
  grpc::ServerUnaryReactor* GetMeshInfo(grpc::CallbackServerContext* context,
                                        const v1::GetMeshInfoRequest* request,
                                        v1::MeshInfo* response) override;
  grpc::ServerUnaryReactor* ListMeshes(grpc::CallbackServerContext* context,
                                       const v1::ListMeshesRequest* request,
                                       v1::ListMeshesResponse* response) override;
  grpc::ServerUnaryReactor* DeleteMesh(grpc::CallbackServerContext* context,
                                       const v1::DeleteMeshRequest* request,
                                       v1::DeleteMeshResponse* response) override;
  grpc::ServerWriteReactor<v1::MeshChunk>* GetMeshGeometry(
      grpc::CallbackServerContext* context, const v1::GetMeshInfoRequest* request) override;
  grpc::ServerWriteReactor<v1::DistanceChunk>* ComputeDistance(
      grpc::CallbackServerContext* context, const v1::DistanceRequest* request) override;
  grpc::ServerWriteReactor<v1::BatchComputeChunk>* BatchCompute(
      grpc::CallbackServerContext* context, const v1::BatchComputeRequest* request) override;

  ServiceStats stats() const;

  // State shared with the reactors (defined in the .cpp).
  struct State {
    ServiceConfig config;
    WorkerPool* pool;
    RequestLog* log;
    MeshCache meshes;
    ReferenceFieldCache references;
    MeshStore* store = nullptr;
    std::atomic<std::uint64_t> uploads{0};
    std::atomic<std::uint64_t> store_reloads{0};
    std::atomic<std::size_t> active_uploads{0};
    std::atomic<std::uint64_t> computes{0};
    // Meshes being read back from the store, by id: a call that needs one of them waits for
    // that read instead of repeating it.
    std::mutex reloads_mutex{};
    std::map<std::string, std::shared_future<absl::StatusOr<std::shared_ptr<const CachedMesh>>>>
        reloads{};
  };

 private:
  State state_;
};

}  // namespace geodesic::service
