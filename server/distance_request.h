// A DistanceRequest message checked and converted for the repository, its answer computed on a
// worker, and the answer written into DistanceChunk messages: the proto side of a distance
// query, shared by ComputeDistance and BatchCompute.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "absl/status/statusor.h"
#include "core/distance_query.h"
#include "core/surface_point.h"
#include "geodesic/v1/geodesic.pb.h"
#include "server/mesh_repository.h"
#include "server/reactor_support.h"
#include "server/service_state.h"

namespace geodesic::service {

// Everything that can be decided without the mesh data or a march is decided at parsing, on
// the gRPC thread, so bad requests never queue.
struct ParsedDistanceRequest {
  MeshRepository::Location mesh;
  std::vector<SurfacePoint> sources;
  // Null or empty: values at every vertex. Shared by the rows of a matrix.
  std::shared_ptr<const std::vector<SurfacePoint>> targets;
  DistanceOptions options;
  bool return_shadow = false;
  std::uint32_t values_per_chunk = 0;
  v1::ValueEncoding value_encoding = v1::VALUE_ENCODING_REPEATED_DOUBLE;

  std::span<const SurfacePoint> target_span() const {
    return targets ? std::span<const SurfacePoint>(*targets) : std::span<const SurfacePoint>();
  }
};

// InvalidArgument / ResourceExhausted naming the field and the limit; NotFound for an unknown
// mesh.
absl::StatusOr<ParsedDistanceRequest> ParseDistanceRequest(ServiceState& state,
                                                           const v1::DistanceRequest& request);

// A matrix request as one parsed request per row (each with one of the sources, all sharing the
// targets). InvalidArgument for a matrix without targets, and ParseDistanceRequest's errors.
absl::StatusOr<std::vector<ParsedDistanceRequest>> ParseDistanceMatrixRequest(
    ServiceState& state, const v1::DistanceMatrixRequest& request);

// On a worker: answers a parsed request, reading its mesh back from the store first if it was
// evicted. The outcome owns (or shares) its values, so the mesh is let go of before returning:
// it may be evicted while the values are streamed. With `held_mesh`, the mesh is kept there
// instead, for a caller that goes on computing on it (paths along the field).
absl::StatusOr<DistanceOutcome> ComputeParsed(
    ServiceState& state, ParsedDistanceRequest& request, const CallCancellation& cancellation,
    std::shared_ptr<const CachedMesh>* held_mesh = nullptr);

// Fills `chunk` with values [offset, offset + count) of the outcome, plus the summary for the
// first chunk. Returns the offset after the chunk.
std::size_t FillDistanceChunk(const DistanceOutcome& outcome, const ParsedDistanceRequest& request,
                              double queue_ms, std::size_t offset, v1::DistanceChunk* chunk);

}  // namespace geodesic::service
