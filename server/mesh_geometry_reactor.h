// GetMeshGeometry: streams a stored mesh's arrays back as MeshChunk messages.
#pragma once

#include "geodesic/v1/geodesic.grpc.pb.h"
#include "grpcpp/grpcpp.h"
#include "server/service_state.h"

namespace geodesic::service {

grpc::ServerWriteReactor<v1::MeshChunk>* StartMeshGeometry(ServiceState& state,
                                                           grpc::CallbackServerContext* context,
                                                           const v1::GetMeshInfoRequest& request);

}  // namespace geodesic::service
