// ComputePath: parsed on gRPC's thread (distance_request.h, with its targets kept aside), the
// field computed on a worker through the repository like any distance query
// (MeshRepository::Compute, the whole mesh), the paths traced along it (core/geodesic_path.h)
// on the same worker, and streamed one path per chunk.
#pragma once

#include "geodesic/v1/geodesic.grpc.pb.h"
#include "grpcpp/grpcpp.h"
#include "server/service_state.h"

namespace geodesic::service {

grpc::ServerWriteReactor<v1::PathChunk>* StartComputePath(ServiceState& state,
                                                          grpc::CallbackServerContext* context,
                                                          const v1::PathRequest& request);

}  // namespace geodesic::service
