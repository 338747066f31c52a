// UploadMesh: receives the chunks on gRPC's threads (MeshUploadAssembler), then validates,
// hashes, deduplicates, prepares and stores the mesh on a worker (MeshRepository::Put).
#pragma once

#include "geodesic/v1/geodesic.grpc.pb.h"
#include "grpcpp/grpcpp.h"
#include "server/service_state.h"

namespace geodesic::service {

// The reactor of an admitted UploadMesh call; it answers `response` and releases its slot of
// state.active_uploads (which the caller took), and the data it received, as it sends the
// call's status.
grpc::ServerReadReactor<v1::MeshChunk>* StartUploadMesh(ServiceState& state,
                                                        grpc::CallbackServerContext* context,
                                                        v1::MeshInfo* response);

}  // namespace geodesic::service
