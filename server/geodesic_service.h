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

#include "geodesic/v1/geodesic.grpc.pb.h"
#include "server/mesh_cache.h"
#include "server/reference_cache.h"
#include "server/request_log.h"
#include "server/worker_pool.h"

namespace geodesic::service {

// Request limits; exceeding one is RESOURCE_EXHAUSTED.
struct ServiceLimits {
  std::uint64_t max_mesh_vertices = 100'000'000;
  std::uint64_t max_mesh_faces = 200'000'000;
  std::uint64_t max_file_bytes = std::uint64_t{4} << 30;  // 4 GiB
  std::size_t max_sources = 1'000'000;
  std::size_t max_batch_requests = 1024;
  // Distance values per streamed chunk when the request leaves it at 0 (1 MiB of doubles), and
  // the largest a request may ask for (keeps every message under gRPC's default 4 MiB limit).
  std::uint32_t default_values_per_chunk = 131072;
  std::uint32_t max_values_per_chunk = 393216;
};

struct ServiceConfig {
  std::size_t cache_bytes = std::size_t{4} << 30;            // mesh cache budget
  std::size_t reference_cache_bytes = std::size_t{1} << 30;  // reference-field cache budget
  ServiceLimits limits;
};

// Counters for tests and the health of a running server.
struct ServiceStats {
  std::uint64_t uploads = 0;
  std::uint64_t computes = 0;  // distance computations run (batch items included)
  std::size_t meshes = 0;
  std::size_t mesh_cache_bytes = 0;
  ReferenceCacheStats reference_cache;
};

class GeodesicServiceImpl final : public v1::GeodesicService::CallbackService {
 public:
  // `pool` and `log` must outlive the service and every call it serves.
  GeodesicServiceImpl(const ServiceConfig& config, WorkerPool* pool, RequestLog* log);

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
    std::atomic<std::uint64_t> uploads{0};
    std::atomic<std::uint64_t> computes{0};
  };

 private:
  State state_;
};

}  // namespace geodesic::service
