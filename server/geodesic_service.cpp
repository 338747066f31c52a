#include "server/geodesic_service.h"

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "core/status_macros.h"
#include "proto/conversions.h"
#include "server/call_admission.h"
#include "server/distance_reactors.h"
#include "server/mesh_geometry_reactor.h"
#include "server/path_reactor.h"
#include "server/upload_reactor.h"

namespace geodesic::service {

GeodesicServiceImpl::GeodesicServiceImpl(const ServiceConfig& config, WorkerPool* pool,
                                         RequestLog* log, MeshStore* store)
    : state_(config, pool, log, store) {}

StoreLoadReport GeodesicServiceImpl::LoadStore(RequestLog* events) {
  return state_.repository.LoadStore([events](const std::string& file, const std::string& reason) {
    events->Write(RequestLog::Line("event", "store_skip").Add("file", file).Add("reason", reason));
  });
}

grpc::ServerReadReactor<v1::MeshChunk>* GeodesicServiceImpl::UploadMesh(
    grpc::CallbackServerContext* context, v1::MeshInfo* response) {
  using Reactor = grpc::ServerReadReactor<v1::MeshChunk>;
  return AdmitStreaming<Reactor>(state_, context, "UploadMesh", [&]() -> Reactor* {
    // Counted here and released when the reactor sends the call's status, so the limit covers
    // receiving and preparing alike.
    const std::size_t limit = state_.config.limits.max_concurrent_uploads;
    if (state_.active_uploads.fetch_add(1, std::memory_order_relaxed) >= limit) {
      state_.active_uploads.fetch_sub(1, std::memory_order_relaxed);
      return new RefusedCall<Reactor>(
          state_, context, "UploadMesh",
          absl::ResourceExhaustedError(
              absl::StrCat("the server is receiving its limit of ", limit,
                           " concurrent uploads (--max-concurrent-uploads); retry later")));
    }
    return StartUploadMesh(state_, context, response);
  });
}

grpc::ServerUnaryReactor* GeodesicServiceImpl::GetMeshInfo(grpc::CallbackServerContext* context,
                                                           const v1::GetMeshInfoRequest* request,
                                                           v1::MeshInfo* response) {
  const auto answer = [this, request, response]() -> absl::Status {
    ASSIGN_OR_RETURN(const MeshInfo info, state_.repository.Info(request->mesh_id()));
    *response = ToProto(info);
    return absl::OkStatus();
  };
  // An evicted mesh is answered from the store's record of it: no file is read on this thread.
  // Only a mesh another server put in a shared store is read, on a worker.
  if (state_.repository.InfoNeedsRead(request->mesh_id())) {
    return ServeUnaryOnWorker(state_, context, "GetMeshInfo", request->mesh_id(), answer);
  }
  return ServeUnary(state_, context, "GetMeshInfo", request->mesh_id(), answer);
}

grpc::ServerUnaryReactor* GeodesicServiceImpl::ListMeshes(grpc::CallbackServerContext* context,
                                                          const v1::ListMeshesRequest* request,
                                                          v1::ListMeshesResponse* response) {
  return ServeUnary(state_, context, "ListMeshes", "", [&]() -> absl::Status {
    response->set_cache_bytes_used(state_.repository.bytes_used());
    response->set_cache_bytes_budget(state_.repository.budget_bytes());
    // Mesh infos are added while their serialized bytes stay under the limit, so a response
    // never trips a client's receive limit, however many meshes the store holds.
    const std::size_t byte_limit = state_.config.limits.max_list_response_bytes;
    std::size_t bytes = 0;
    const auto add_within_limit = [&](const MeshInfo& info) {
      v1::MeshInfo proto = ToProto(info);
      const std::size_t size = proto.ByteSizeLong();
      if (response->meshes_size() > 0 && bytes + size > byte_limit) return false;
      bytes += size;
      *response->add_meshes() = std::move(proto);
      return true;
    };
    if (request->page_size() == 0) {
      if (!request->page_token().empty()) {
        return absl::InvalidArgumentError("page_token given without a page_size");
      }
      const std::vector<MeshInfo> infos = state_.repository.List();
      for (const MeshInfo& info : infos) {
        if (!add_within_limit(info)) {
          return absl::ResourceExhaustedError(
              absl::StrCat("the ", infos.size(), " meshes' infos pass the ", byte_limit,
                           " bytes of one response (--max-list-response-bytes); list them in pages "
                           "(page_size), as geodesic list does"));
        }
      }
      return absl::OkStatus();
    }
    // The token is the last mesh id of the previous page: pages are in id order.
    std::optional<MeshId> after;
    if (!request->page_token().empty()) {
      absl::StatusOr<MeshId> id = MeshId::Parse(request->page_token());
      if (!id.ok()) {
        return absl::InvalidArgumentError(absl::StrCat("page_token '",
                                                       request->page_token().substr(0, 64),
                                                       "' is not a token this server gave"));
      }
      after = *id;
    }
    const MeshRepository::Page page = state_.repository.ListPage(request->page_size(), after);
    std::size_t listed = 0;
    while (listed < page.meshes.size() && add_within_limit(page.meshes[listed])) ++listed;
    if (page.more || listed < page.meshes.size()) {
      response->set_next_page_token(page.meshes[listed - 1].id.str());
    }
    return absl::OkStatus();
  });
}

grpc::ServerUnaryReactor* GeodesicServiceImpl::DeleteMesh(grpc::CallbackServerContext* context,
                                                          const v1::DeleteMeshRequest* request,
                                                          v1::DeleteMeshResponse* response) {
  return ServeUnary(state_, context, "DeleteMesh", request->mesh_id(), [&]() -> absl::Status {
    ASSIGN_OR_RETURN(const std::size_t freed, state_.repository.Erase(request->mesh_id()));
    response->set_freed_bytes(freed);
    return absl::OkStatus();
  });
}

grpc::ServerWriteReactor<v1::MeshChunk>* GeodesicServiceImpl::GetMeshGeometry(
    grpc::CallbackServerContext* context, const v1::GetMeshInfoRequest* request) {
  return AdmitStreaming<grpc::ServerWriteReactor<v1::MeshChunk>>(
      state_, context, "GetMeshGeometry",
      [&] { return StartMeshGeometry(state_, context, *request); });
}

grpc::ServerWriteReactor<v1::DistanceChunk>* GeodesicServiceImpl::ComputeDistance(
    grpc::CallbackServerContext* context, const v1::DistanceRequest* request) {
  return AdmitStreaming<grpc::ServerWriteReactor<v1::DistanceChunk>>(
      state_, context, "ComputeDistance",
      [&] { return StartComputeDistance(state_, context, *request); });
}

grpc::ServerWriteReactor<v1::DistanceMatrixChunk>* GeodesicServiceImpl::ComputeDistanceMatrix(
    grpc::CallbackServerContext* context, const v1::DistanceMatrixRequest* request) {
  return AdmitStreaming<grpc::ServerWriteReactor<v1::DistanceMatrixChunk>>(
      state_, context, "ComputeDistanceMatrix",
      [&] { return StartComputeDistanceMatrix(state_, context, *request); });
}

grpc::ServerWriteReactor<v1::BatchComputeChunk>* GeodesicServiceImpl::BatchCompute(
    grpc::CallbackServerContext* context, const v1::BatchComputeRequest* request) {
  return AdmitStreaming<grpc::ServerWriteReactor<v1::BatchComputeChunk>>(
      state_, context, "BatchCompute",
      [&] { return StartBatchCompute(state_, context, *request); });
}

grpc::ServerWriteReactor<v1::PathChunk>* GeodesicServiceImpl::ComputePath(
    grpc::CallbackServerContext* context, const v1::PathRequest* request) {
  return AdmitStreaming<grpc::ServerWriteReactor<v1::PathChunk>>(
      state_, context, "ComputePath", [&] { return StartComputePath(state_, context, *request); });
}

ServiceStats GeodesicServiceImpl::stats() const {
  ServiceStats stats;
  stats.uploads = state_.uploads.load();
  stats.store_reloads = state_.repository.store_reloads();
  stats.active_uploads = state_.active_uploads.load();
  stats.computes = state_.computes.load();
  stats.meshes = state_.repository.size();
  stats.mesh_cache_bytes = state_.repository.bytes_used();
  stats.result_bytes_held = state_.results.bytes_held();
  stats.mesh_cache_budget_bytes = state_.repository.budget_bytes();
  stats.mesh_cache = state_.repository.mesh_cache_counters();
  stats.reference_cache = state_.repository.reference_cache_stats();
  stats.store = state_.repository.store_counters();
  return stats;
}

}  // namespace geodesic::service
