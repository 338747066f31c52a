#include "proto/conversions.h"

#include <cstring>
#include <variant>

#include "absl/strings/str_cat.h"
#include "core/little_endian.h"
#include "core/status_macros.h"

namespace geodesic::service {

grpc::Status ToGrpcStatus(const absl::Status& status) {
  if (status.ok()) return grpc::Status::OK;
  return grpc::Status(static_cast<grpc::StatusCode>(status.code()), std::string(status.message()));
}

absl::Status FromGrpcStatus(const grpc::Status& status) {
  if (status.ok()) return absl::OkStatus();
  return absl::Status(static_cast<absl::StatusCode>(status.error_code()), status.error_message());
}

v1::SurfacePoint ToProto(const SurfacePoint& point) {
  v1::SurfacePoint out;
  if (const VertexId* vertex = std::get_if<VertexId>(&point.location)) {
    out.set_vertex(*vertex);
  } else {
    const FacePoint& face_point = std::get<FacePoint>(point.location);
    v1::FacePoint* face = out.mutable_face_point();
    face->set_face(face_point.face);
    for (double b : face_point.barycentric) face->add_barycentric(b);
  }
  return out;
}

absl::StatusOr<SurfacePoint> FromProto(const v1::SurfacePoint& point, std::size_t index,
                                       absl::string_view role) {
  switch (point.location_case()) {
    case v1::SurfacePoint::kVertex:
      return SurfacePoint::AtVertex(point.vertex());
    case v1::SurfacePoint::kFacePoint: {
      const v1::FacePoint& face = point.face_point();
      if (face.barycentric_size() != 3) {
        return absl::InvalidArgumentError(
            absl::StrCat(role, " ", index, " is a face point with ", face.barycentric_size(),
                         " barycentric coordinates; it needs exactly 3"));
      }
      return SurfacePoint::InFace(face.face(),
                                  {face.barycentric(0), face.barycentric(1), face.barycentric(2)});
    }
    case v1::SurfacePoint::LOCATION_NOT_SET:
      break;
  }
  return absl::InvalidArgumentError(
      absl::StrCat(role, " ", index, " has no location (set vertex or face_point)"));
}

absl::StatusOr<std::vector<SurfacePoint>> SurfacePointsFromProto(
    const google::protobuf::RepeatedPtrField<v1::SurfacePoint>& points, absl::string_view role) {
  std::vector<SurfacePoint> out;
  out.reserve(points.size());
  for (int i = 0; i < points.size(); ++i) {
    absl::StatusOr<SurfacePoint> point = FromProto(points[i], static_cast<std::size_t>(i), role);
    if (!point.ok()) return point.status();
    out.push_back(*point);
  }
  return out;
}

absl::Status ValidateValueEncoding(v1::ValueEncoding encoding) {
  switch (encoding) {
    case v1::VALUE_ENCODING_REPEATED_DOUBLE:
    case v1::VALUE_ENCODING_FLOAT64_LE:
    case v1::VALUE_ENCODING_FLOAT32_LE:
      return absl::OkStatus();
    default:
      return absl::InvalidArgumentError(
          absl::StrCat("unknown value_encoding ", static_cast<int>(encoding)));
  }
}

absl::Status SetChunkValues(std::span<const double> values, v1::ValueEncoding encoding,
                            v1::DistanceChunk* chunk) {
  RETURN_IF_ERROR(ValidateValueEncoding(encoding));
  if (encoding == v1::VALUE_ENCODING_REPEATED_DOUBLE) {
    google::protobuf::RepeatedField<double>* out = chunk->mutable_values();
    out->Resize(static_cast<int>(values.size()), 0.0);
    std::memcpy(out->mutable_data(), values.data(), values.size() * sizeof(double));
    return absl::OkStatus();
  }
  std::string* bytes = chunk->mutable_packed_values();
  bytes->clear();
  if (encoding == v1::VALUE_ENCODING_FLOAT64_LE) {
    bytes->reserve(values.size() * sizeof(double));
    for (double value : values) AppendLittleEndian(*bytes, value);
  } else {
    bytes->reserve(values.size() * sizeof(float));
    for (double value : values) AppendLittleEndian(*bytes, static_cast<float>(value));
  }
  return absl::OkStatus();
}

absl::StatusOr<std::size_t> ChunkValueCount(const v1::DistanceChunk& chunk,
                                            v1::ValueEncoding encoding) {
  RETURN_IF_ERROR(ValidateValueEncoding(encoding));
  if (encoding == v1::VALUE_ENCODING_REPEATED_DOUBLE) {
    return static_cast<std::size_t>(chunk.values_size());
  }
  const std::size_t width =
      encoding == v1::VALUE_ENCODING_FLOAT64_LE ? sizeof(double) : sizeof(float);
  if (chunk.packed_values().size() % width != 0) {
    return absl::DataLossError(absl::StrCat("packed values of ", chunk.packed_values().size(),
                                            " bytes are not a whole number of ", width,
                                            "-byte values"));
  }
  return chunk.packed_values().size() / width;
}

void CopyChunkValues(const v1::DistanceChunk& chunk, v1::ValueEncoding encoding, double* out) {
  if (encoding == v1::VALUE_ENCODING_REPEATED_DOUBLE) {
    if (chunk.values_size() > 0) {
      std::memcpy(out, chunk.values().data(), chunk.values_size() * sizeof(double));
    }
    return;
  }
  const char* bytes = chunk.packed_values().data();
  if (encoding == v1::VALUE_ENCODING_FLOAT64_LE) {
    for (std::size_t i = 0; i < chunk.packed_values().size() / sizeof(double); ++i) {
      out[i] = LoadLittleEndian<double>(bytes + i * sizeof(double));
    }
    return;
  }
  for (std::size_t i = 0; i < chunk.packed_values().size() / sizeof(float); ++i) {
    out[i] = LoadLittleEndian<float>(bytes + i * sizeof(float));
  }
}

v1::Method ToProto(DistanceMethod method) {
  return method == DistanceMethod::kFastMarching ? v1::METHOD_FMM : v1::METHOD_OPEN_BOUNDARY;
}

absl::StatusOr<DistanceMethod> FromProto(v1::Method method) {
  switch (method) {
    case v1::METHOD_FMM:
      return DistanceMethod::kFastMarching;
    case v1::METHOD_UNSPECIFIED:
    case v1::METHOD_OPEN_BOUNDARY:
      return DistanceMethod::kOpenBoundary;
    default:
      break;
  }
  return absl::InvalidArgumentError(absl::StrCat("unknown method ", static_cast<int>(method),
                                                 " (expected METHOD_FMM or METHOD_OPEN_BOUNDARY)"));
}

std::string_view MethodName(DistanceMethod method) {
  return method == DistanceMethod::kFastMarching ? "fmm" : "open_boundary";
}

v1::MeshInfo ToProto(const MeshInfo& info) {
  v1::MeshInfo out;
  out.set_mesh_id(info.id.str());
  out.set_name(info.name);
  out.set_num_vertices(info.num_vertices);
  out.set_num_faces(info.num_faces);
  out.set_num_edges(info.num_edges);
  out.set_num_isolated_vertices(info.num_isolated_vertices);
  out.set_num_components(info.num_components);
  out.set_euler_characteristic(info.euler_characteristic);
  out.set_genus(info.genus);
  out.set_watertight(info.watertight);
  out.set_nonorientable(!info.orientable);
  out.set_nonorientable_genus(info.nonorientable_genus);
  out.set_num_boundary_loops(info.num_boundary_loops);
  for (const MeshInfo::Loop& loop : info.boundary_loops) {
    v1::BoundaryLoopInfo* loop_out = out.add_boundary_loops();
    loop_out->set_num_vertices(loop.num_vertices);
    loop_out->set_perimeter(loop.perimeter);
  }
  const auto set_vec = [](const Vec3& v, v1::Vec3* vec_out) {
    vec_out->set_x(v.x);
    vec_out->set_y(v.y);
    vec_out->set_z(v.z);
  };
  set_vec(info.bounding_box.min, out.mutable_bounding_box_min());
  set_vec(info.bounding_box.max, out.mutable_bounding_box_max());
  out.set_mean_edge_length(info.mean_edge_length);
  out.set_total_area(info.total_area);
  out.set_memory_bytes(info.memory_bytes);
  return out;
}

v1::GeodesicPath ToProto(const GeodesicPath& path) {
  v1::GeodesicPath out;
  for (const PathPoint& p : path.points) {
    v1::PathPoint* q = out.add_points();
    q->set_face(p.face);
    q->set_b0(p.barycentric[0]);
    q->set_b1(p.barycentric[1]);
    q->set_b2(p.barycentric[2]);
    q->mutable_position()->set_x(p.position.x);
    q->mutable_position()->set_y(p.position.y);
    q->mutable_position()->set_z(p.position.z);
    q->set_across_hole(p.across_hole);
  }
  out.set_length(path.length);
  out.set_across_hole_length(path.across_hole_length);
  out.set_field_value(path.field_value);
  out.set_source(static_cast<std::uint32_t>(path.source));
  out.set_unreached(path.unreached);
  out.set_traced_length(path.traced_length);
  return out;
}

GeodesicPath FromProto(const v1::GeodesicPath& path) {
  GeodesicPath out;
  for (const v1::PathPoint& q : path.points()) {
    PathPoint p;
    p.face = q.face();
    p.barycentric = {q.b0(), q.b1(), q.b2()};
    p.position = {q.position().x(), q.position().y(), q.position().z()};
    p.across_hole = q.across_hole();
    out.points.push_back(p);
  }
  out.length = path.length();
  out.across_hole_length = path.across_hole_length();
  out.field_value = path.field_value();
  out.source = path.source();
  out.unreached = path.unreached();
  out.traced_length = path.traced_length();
  return out;
}

}  // namespace geodesic::service
