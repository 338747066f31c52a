// Conversions between the geodesic.v1 messages and the core types, shared by the server and the
// client library. The core never sees a proto; these functions are the only place that does both.
#pragma once

#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "common/mesh_info.h"
#include "core/geodesic_path.h"
#include "core/prepared_mesh.h"
#include "core/surface_point.h"
#include "geodesic/v1/geodesic.pb.h"
#include "grpcpp/support/status.h"

namespace geodesic::service {

// absl::StatusCode and grpc::StatusCode share their numbering (both follow google.rpc.Code),
// so the code passes through unchanged and the message is kept verbatim.
grpc::Status ToGrpcStatus(const absl::Status& status);
absl::Status FromGrpcStatus(const grpc::Status& status);

v1::SurfacePoint ToProto(const SurfacePoint& point);
// InvalidArgument naming the point by its role ("source", "target") and index when the message
// has no location or a face point does not have exactly three barycentric coordinates. Whether
// the point lies on a particular mesh is checked later by the core.
absl::StatusOr<SurfacePoint> FromProto(const v1::SurfacePoint& point, std::size_t index,
                                       absl::string_view role = "source");
absl::StatusOr<std::vector<SurfacePoint>> SurfacePointsFromProto(
    const google::protobuf::RepeatedPtrField<v1::SurfacePoint>& points,
    absl::string_view role = "source");

v1::Method ToProto(DistanceMethod method);
// METHOD_UNSPECIFIED maps to the core default (open boundary); an unknown enum value (from a
// newer client) is InvalidArgument.
absl::StatusOr<DistanceMethod> FromProto(v1::Method method);
// "fmm" or "open_boundary", the spelling the CLI and the logs use.
std::string_view MethodName(DistanceMethod method);

// Values of a result chunk in `encoding` (DistanceChunk.values or .packed_values), and back:
// InvalidArgument for an unknown encoding (from a newer client), DataLoss for packed bytes that
// are not a whole number of values.
absl::Status SetChunkValues(std::span<const double> values, v1::ValueEncoding encoding,
                            v1::DistanceChunk* chunk);
absl::Status ValidateValueEncoding(v1::ValueEncoding encoding);
// The number of values the chunk carries, whichever field holds them.
absl::StatusOr<std::size_t> ChunkValueCount(const v1::DistanceChunk& chunk,
                                            v1::ValueEncoding encoding);
// Copies the chunk's values (ChunkValueCount of them) to `out` as doubles.
void CopyChunkValues(const v1::DistanceChunk& chunk, v1::ValueEncoding encoding, double* out);

// A geodesic path on the wire and back, every field unchanged.
v1::GeodesicPath ToProto(const GeodesicPath& path);
GeodesicPath FromProto(const v1::GeodesicPath& path);

// The wire form of a mesh summary (already_stored left false: it describes a call, not a mesh).
v1::MeshInfo ToProto(const MeshInfo& info);

}  // namespace geodesic::service
