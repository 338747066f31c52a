// ComputeDistance, BatchCompute and ComputeDistanceMatrix: parse on gRPC's thread
// (distance_request.h), compute on a worker (MeshRepository::Compute), stream the values in chunks.
#pragma once

#include "geodesic/v1/geodesic.grpc.pb.h"
#include "grpcpp/grpcpp.h"
#include "server/service_state.h"

namespace geodesic::service {

grpc::ServerWriteReactor<v1::DistanceChunk>* StartComputeDistance(
    ServiceState& state, grpc::CallbackServerContext* context, const v1::DistanceRequest& request);
grpc::ServerWriteReactor<v1::BatchComputeChunk>* StartBatchCompute(
    ServiceState& state, grpc::CallbackServerContext* context,
    const v1::BatchComputeRequest& request);
grpc::ServerWriteReactor<v1::DistanceMatrixChunk>* StartComputeDistanceMatrix(
    ServiceState& state, grpc::CallbackServerContext* context,
    const v1::DistanceMatrixRequest& request);

}  // namespace geodesic::service
