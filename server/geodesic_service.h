// The geodesic.v1.GeodesicService implementation on gRPC's callback API.
//
// Handlers run on gRPC's threads and only parse, look up and stream; every mesh build and every
// march is handed to the WorkerPool, and the reactor is finished from the worker task. Client
// cancellation and deadlines flip a flag that the marches poll every kCancelPollInterval steps
// (core/execution_context.h), so they stop within a few milliseconds.
#pragma once

#include <cstddef>
#include <cstdint>

#include "geodesic/v1/geodesic.grpc.pb.h"
#include "server/mesh_repository.h"
#include "server/mesh_store.h"
#include "server/request_log.h"
#include "server/service_config.h"
#include "server/service_state.h"
#include "server/worker_pool.h"

namespace geodesic::service {

// Counters for tests and the health of a running server.
struct ServiceStats {
  std::uint64_t uploads = 0;
  std::uint64_t store_reloads = 0;  // meshes read back from the store after an eviction
  std::size_t active_uploads = 0;   // uploads being received or prepared now
  std::uint64_t computes = 0;       // distance computations run (batch items included)
  std::size_t meshes = 0;
  std::size_t mesh_cache_bytes = 0;
  std::size_t result_bytes_held = 0;  // computed results held for calls still streaming them
  std::size_t mesh_cache_budget_bytes = 0;
  MeshCacheCounters mesh_cache;
  ReferenceCacheStats reference_cache;
  MeshStoreCounters store;  // all zero without a store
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
  grpc::ServerWriteReactor<v1::DistanceMatrixChunk>* ComputeDistanceMatrix(
      grpc::CallbackServerContext* context, const v1::DistanceMatrixRequest* request) override;
  grpc::ServerWriteReactor<v1::PathChunk>* ComputePath(grpc::CallbackServerContext* context,
                                                       const v1::PathRequest* request) override;

  ServiceStats stats() const;
  // The calls' status codes and the computations' latencies (server/metrics_endpoint.h).
  ServiceMetrics& metrics() { return state_.metrics; }

 private:
  ServiceState state_;
};

}  // namespace geodesic::service
