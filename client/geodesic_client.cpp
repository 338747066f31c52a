#include "client/geodesic_client.h"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <list>
#include <map>
#include <optional>
#include <set>
#include <utility>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "common/auth_token.h"
#include "common/mesh_id.h"
#include "common/tls_files.h"
#include "common/utf8.h"
#include "core/file_bytes.h"
#include "core/mesh_io.h"
#include "core/status_macros.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "grpcpp/grpcpp.h"
#include "proto/conversions.h"

namespace geodesic::client {
namespace {

using service::FromGrpcStatus;

// Meshes asked for per ListMeshes page by ListAllMeshes; the server returns fewer when their
// infos would pass its response limit.
constexpr std::uint32_t kListPageSize = 1000;

// Copies the values of one chunk into the result, checking that it stays inside the field.
absl::Status AbsorbChunk(const v1::DistanceChunk& chunk, bool first, RemoteDistanceResult* result,
                         std::size_t* received, v1::ValueEncoding* encoding) {
  if (first) {
    if (!chunk.has_summary()) return absl::DataLossError("first result chunk has no summary");
    const v1::DistanceSummary& summary = chunk.summary();
    // A server older than num_values sends one value per vertex.
    const std::size_t num_values =
        summary.num_values() > 0 ? summary.num_values() : summary.num_vertices();
    result->num_vertices = summary.num_vertices();
    result->distance.assign(num_values, kInfinity);
    if (summary.has_shadow()) result->shadow.assign(num_values, 0);
    result->unreached_count = summary.unreached_count();
    result->shadow_count = summary.shadow_count();
    result->corrected_count = summary.corrected_count();
    result->method = summary.method() == v1::METHOD_FMM ? DistanceMethod::kFastMarching
                                                        : DistanceMethod::kOpenBoundary;
    result->reference_cache_hit = summary.reference_cache_hit();
    result->compute_ms = summary.compute_ms();
    result->queue_ms = summary.queue_ms();
    *encoding = summary.value_encoding();
  }
  const std::size_t n = result->distance.size();
  const std::size_t offset = chunk.offset();
  ASSIGN_OR_RETURN(const std::size_t count, service::ChunkValueCount(chunk, *encoding));
  if (offset > n || count > n - offset) {
    return absl::DataLossError(absl::StrCat("result chunk [", offset, ", ", offset + count,
                                            ") lies outside the ", n, " values"));
  }
  service::CopyChunkValues(chunk, *encoding, result->distance.data() + offset);
  if (!result->shadow.empty()) {
    if (chunk.shadow().size() != count) {
      return absl::DataLossError("result chunk's shadow mask does not match its values");
    }
    std::memcpy(result->shadow.data() + offset, chunk.shadow().data(), count);
  }
  *received += count;
  return absl::OkStatus();
}

// A result being received: the values so far and what the stream has said of them.
struct PartialResult {
  RemoteDistanceResult result;
  std::size_t received = 0;
  bool any_chunk = false;
  v1::ValueEncoding encoding = v1::VALUE_ENCODING_REPEATED_DOUBLE;

  absl::Status Absorb(const v1::DistanceChunk& chunk) {
    const bool first = !any_chunk;
    any_chunk = true;
    return AbsorbChunk(chunk, first, &result, &received, &encoding);
  }
};

absl::Status CheckComplete(const RemoteDistanceResult& result, std::size_t received,
                           bool any_chunk) {
  if (!any_chunk) return absl::DataLossError("the server sent no result");
  if (received != result.distance.size()) {
    return absl::DataLossError(
        absl::StrCat("received ", received, " of ", result.distance.size(), " distance values"));
  }
  return absl::OkStatus();
}

}  // namespace

namespace internal {

// Keeps a canceller attached to a context for the duration of one call.
class CancellerScope {
 public:
  CancellerScope(CallCanceller* canceller, grpc::ClientContext* context) : canceller_(canceller) {
    if (canceller_ != nullptr) canceller_->Attach(context);
  }
  ~CancellerScope() {
    if (canceller_ != nullptr) canceller_->Detach();
  }
  CancellerScope(const CancellerScope&) = delete;
  CancellerScope& operator=(const CancellerScope&) = delete;

 private:
  CallCanceller* canceller_;
};

// The meshes a client uploaded as arrays under its retry policy, for uploading again after a
// NOT_FOUND: copies of their arrays, the least recently used dropped first past the budget.
class KeptMeshes {
 public:
  struct Mesh {
    std::string name;
    std::vector<Vec3> positions;
    std::vector<Triangle> triangles;
    std::size_t bytes() const {
      return positions.size() * sizeof(Vec3) + triangles.size() * sizeof(Triangle);
    }
  };

  explicit KeptMeshes(std::size_t budget_bytes) : budget_bytes_(budget_bytes) {}

  void Keep(const std::string& id, std::span<const Vec3> positions,
            std::span<const Triangle> triangles, const std::string& name) {
    if (budget_bytes_ == 0 || positions.size_bytes() + triangles.size_bytes() > budget_bytes_) {
      return;
    }
    auto mesh = std::make_shared<const Mesh>(
        Mesh{name, {positions.begin(), positions.end()}, {triangles.begin(), triangles.end()}});
    std::lock_guard<std::mutex> lock(mutex_);
    EraseLocked(id);
    recency_.push_front(id);
    bytes_ += mesh->bytes();
    meshes_.emplace(id, Entry{std::move(mesh), recency_.begin()});
    while (bytes_ > budget_bytes_) EraseLocked(recency_.back());
  }

  std::shared_ptr<const Mesh> Find(const std::string& id) {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = meshes_.find(id);
    if (it == meshes_.end()) return nullptr;
    recency_.splice(recency_.begin(), recency_, it->second.recency);
    return it->second.mesh;
  }

  void Forget(const std::string& id) {
    std::lock_guard<std::mutex> lock(mutex_);
    EraseLocked(id);
  }

 private:
  struct Entry {
    std::shared_ptr<const Mesh> mesh;
    std::list<std::string>::iterator recency;
  };

  void EraseLocked(const std::string& id) {
    const auto it = meshes_.find(id);
    if (it == meshes_.end()) return;
    bytes_ -= it->second.mesh->bytes();
    recency_.erase(it->second.recency);
    meshes_.erase(it);
  }

  const std::size_t budget_bytes_;
  std::mutex mutex_;
  std::list<std::string> recency_;  // most recently used first
  std::map<std::string, Entry> meshes_;
  std::size_t bytes_ = 0;
};

}  // namespace internal

// ---------------------------------------------------------------------------------------------

void CallCanceller::Cancel() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (context_ != nullptr) {
    context_->TryCancel();
    cancelled_ = true;
  }
}

void CallCanceller::Attach(grpc::ClientContext* context) {
  std::lock_guard<std::mutex> lock(mutex_);
  context_ = context;
  cancelled_ = false;
}

bool CallCanceller::cancelled_attached_call() {
  std::lock_guard<std::mutex> lock(mutex_);
  return cancelled_;
}

void CallCanceller::Detach() {
  std::lock_guard<std::mutex> lock(mutex_);
  context_ = nullptr;
}

bool IsWellFormedMeshId(std::string_view id) { return MeshId::IsWellFormed(id); }

std::string_view ServingStatusName(ServingStatus status) {
  switch (status) {
    case ServingStatus::kServing:
      return "SERVING";
    case ServingStatus::kNotServing:
      return "NOT_SERVING";
    case ServingStatus::kServiceUnknown:
      return "SERVICE_UNKNOWN";
    case ServingStatus::kUnknown:
      break;
  }
  return "UNKNOWN";
}

v1::DistanceRequest ToProto(const RemoteDistanceRequest& request) {
  v1::DistanceRequest out;
  out.set_mesh_id(request.mesh_id);
  for (const SurfacePoint& source : request.sources) *out.add_sources() = service::ToProto(source);
  out.set_method(service::ToProto(request.method));
  out.set_lambda(request.lambda);
  if (request.max_distance != kInfinity) out.set_max_distance(request.max_distance);
  out.set_return_shadow(request.return_shadow);
  out.set_values_per_chunk(request.values_per_chunk);
  for (const SurfacePoint& target : request.targets) *out.add_targets() = service::ToProto(target);
  out.set_value_encoding(request.value_encoding);
  return out;
}

std::unique_ptr<GeodesicClient> GeodesicClient::Connect(const std::string& address,
                                                        const ClientOptions& options) {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(options.max_receive_message_bytes);
  std::shared_ptr<grpc::ChannelCredentials> credentials;
  if (options.use_tls) {
    grpc::SslCredentialsOptions ssl;
    ssl.pem_root_certs = options.tls_ca_pem;
    credentials = grpc::SslCredentials(ssl);
  } else {
    credentials = grpc::InsecureChannelCredentials();
  }
  return std::make_unique<GeodesicClient>(grpc::CreateCustomChannel(address, credentials, args),
                                          options);
}

absl::Status UseTlsCaFile(const std::string& path, ClientOptions* options) {
  ASSIGN_OR_RETURN(options->tls_ca_pem, ReadPemCertificates(path));
  options->use_tls = true;
  return absl::OkStatus();
}

absl::Status UseAuthTokenFile(const std::string& path, ClientOptions* options) {
  ASSIGN_OR_RETURN(options->auth_token, ReadAuthTokenFile(path));
  return absl::OkStatus();
}

GeodesicClient::GeodesicClient(std::shared_ptr<grpc::Channel> channel, const ClientOptions& options)
    : channel_(std::move(channel)),
      options_(options),
      stub_(v1::GeodesicService::NewStub(channel_)),
      kept_(std::make_unique<internal::KeptMeshes>(options.retry.max_attempts > 1 &&
                                                           options.retry.reupload_on_not_found
                                                       ? options.retry.keep_uploaded_bytes
                                                       : 0)) {}

GeodesicClient::~GeodesicClient() = default;

RetryStats GeodesicClient::retry_stats() const {
  return {.retries = retries_.load(), .reuploads = reuploads_.load()};
}

bool GeodesicClient::BackOff(int attempt, absl::Duration* backoff) {
  if (attempt >= options_.retry.max_attempts) return false;
  absl::SleepFor(*backoff);
  *backoff = std::min(2 * *backoff, options_.retry.max_backoff);
  retries_.fetch_add(1, std::memory_order_relaxed);
  return true;
}

template <typename Attempt>
auto GeodesicClient::WithRetry(const std::string& mesh_id, const CallOptions& call, Attempt attempt)
    -> decltype(attempt()) {
  absl::Duration backoff = options_.retry.initial_backoff;
  for (int n = 1;; ++n) {
    auto result = attempt();
    if (result.ok() || n >= options_.retry.max_attempts) return result;
    const absl::StatusCode code = result.status().code();
    const bool cancelled_elsewhere =
        code == absl::StatusCode::kCancelled &&
        (call.canceller == nullptr || !call.canceller->cancelled_attached_call());
    if (code == absl::StatusCode::kUnavailable || cancelled_elsewhere) {
      if (!BackOff(n, &backoff)) return result;
      continue;
    }
    // Another upload is cheap next to a failed workload: it lands, by its id, on the replica
    // the balancer now sends the mesh's calls to.
    if (code == absl::StatusCode::kNotFound && !mesh_id.empty() &&
        options_.retry.reupload_on_not_found && Reupload(mesh_id, call)) {
      continue;
    }
    return result;
  }
}

bool GeodesicClient::Reupload(const std::string& mesh_id, const CallOptions& call) {
  absl::StatusOr<v1::MeshInfo> uploaded = absl::NotFoundError("no copy of the mesh");
  std::optional<TriangleMesh> provided;
  if (options_.retry.mesh_provider) provided = options_.retry.mesh_provider(mesh_id);
  if (provided.has_value()) {
    // A provider that answers with another mesh must not make this call succeed on it.
    if (MeshId::OfArrays(provided->positions(), provided->triangles()).str() != mesh_id) {
      return false;
    }
    uploaded = UploadArrays(provided->positions(), provided->triangles(), "", mesh_id, call);
  } else if (std::shared_ptr<const internal::KeptMeshes::Mesh> kept = kept_->Find(mesh_id)) {
    uploaded = UploadArrays(kept->positions, kept->triangles, kept->name, mesh_id, call);
  } else {
    return false;
  }
  if (!uploaded.ok()) return false;
  reuploads_.fetch_add(1, std::memory_order_relaxed);
  return true;
}

void GeodesicClient::Prepare(grpc::ClientContext* context, const CallOptions& call,
                             const std::string& mesh_id) const {
  const absl::Duration timeout =
      call.timeout > absl::ZeroDuration() ? call.timeout : options_.timeout;
  context->set_deadline(std::chrono::system_clock::now() + absl::ToChronoMilliseconds(timeout));
  if (!mesh_id.empty()) context->AddMetadata(kMeshIdMetadataKey, mesh_id);
  if (!options_.auth_token.empty()) {
    context->AddMetadata(kAuthorizationMetadataKey, BearerAuthorizationValue(options_.auth_token));
  }
}

absl::StatusOr<v1::MeshInfo> GeodesicClient::Upload(const v1::MeshUploadHeader& header,
                                                    std::span<const Vec3> positions,
                                                    std::span<const Triangle> triangles,
                                                    std::string_view bytes,
                                                    const std::string& mesh_id,
                                                    const CallOptions& call) {
  if (!IsValidUtf8(header.name())) {
    return absl::InvalidArgumentError(
        "the mesh name is not valid UTF-8 (names are protobuf strings, which must be)");
  }
  grpc::ClientContext context;
  Prepare(&context, call, mesh_id);
  internal::CancellerScope canceller_scope(call.canceller, &context);
  v1::MeshInfo info;
  std::unique_ptr<grpc::ClientWriter<v1::MeshChunk>> writer = stub_->UploadMesh(&context, &info);

  const std::size_t chunk_bytes = std::max<std::size_t>(options_.upload_chunk_bytes, 4096);
  v1::MeshChunk chunk;
  *chunk.mutable_header() = header;
  bool header_pending = true;
  bool stream_ok = true;
  const auto send = [&](v1::MeshChunk& message) {
    if (!stream_ok) return;
    // A failed write means the server already finished the call (e.g. it rejected the header);
    // its status comes from Finish below.
    stream_ok = writer->Write(message);
    message.Clear();
    header_pending = false;
  };

  // Positions: whole vertices per message.
  const std::size_t vertices_per_chunk = std::max<std::size_t>(1, chunk_bytes / sizeof(Vec3));
  for (std::size_t begin = 0; begin < positions.size() && stream_ok; begin += vertices_per_chunk) {
    const std::size_t end = std::min(positions.size(), begin + vertices_per_chunk);
    google::protobuf::RepeatedField<double>* out = chunk.mutable_positions();
    out->Reserve(static_cast<int>(3 * (end - begin)));
    for (std::size_t v = begin; v < end; ++v) {
      out->AddAlreadyReserved(positions[v].x);
      out->AddAlreadyReserved(positions[v].y);
      out->AddAlreadyReserved(positions[v].z);
    }
    send(chunk);
  }
  const std::size_t faces_per_chunk = std::max<std::size_t>(1, chunk_bytes / sizeof(Triangle));
  for (std::size_t begin = 0; begin < triangles.size() && stream_ok; begin += faces_per_chunk) {
    const std::size_t end = std::min(triangles.size(), begin + faces_per_chunk);
    google::protobuf::RepeatedField<std::uint32_t>* out = chunk.mutable_triangles();
    out->Resize(static_cast<int>(3 * (end - begin)), 0);
    std::memcpy(out->mutable_data(), triangles.data() + begin, (end - begin) * sizeof(Triangle));
    send(chunk);
  }
  for (std::size_t begin = 0; begin < bytes.size() && stream_ok; begin += chunk_bytes) {
    const std::size_t end = std::min(bytes.size(), begin + chunk_bytes);
    chunk.set_file_bytes(bytes.data() + begin, end - begin);
    send(chunk);
  }
  if (header_pending) send(chunk);  // an empty mesh: still send the header
  if (stream_ok) writer->WritesDone();
  const grpc::Status status = writer->Finish();
  if (!status.ok()) return FromGrpcStatus(status);
  return info;
}

absl::StatusOr<v1::MeshInfo> GeodesicClient::UploadMesh(std::span<const Vec3> positions,
                                                        std::span<const Triangle> triangles,
                                                        const std::string& name,
                                                        const CallOptions& call) {
  const std::string mesh_id = MeshId::OfArrays(positions, triangles).str();
  absl::StatusOr<v1::MeshInfo> info = UploadArrays(positions, triangles, name, mesh_id, call);
  if (info.ok()) kept_->Keep(mesh_id, positions, triangles, name);
  return info;
}

absl::StatusOr<v1::MeshInfo> GeodesicClient::UploadArrays(std::span<const Vec3> positions,
                                                          std::span<const Triangle> triangles,
                                                          const std::string& name,
                                                          const std::string& mesh_id,
                                                          const CallOptions& call) {
  v1::MeshUploadHeader header;
  header.set_name(name);
  header.mutable_raw()->set_num_vertices(positions.size());
  header.mutable_raw()->set_num_faces(triangles.size());
  // Uploads are idempotent (the id is the content's), so an UNAVAILABLE one is sent again.
  return WithRetry("", call,
                   [&] { return Upload(header, positions, triangles, {}, mesh_id, call); });
}

absl::StatusOr<v1::MeshInfo> GeodesicClient::UploadMesh(const TriangleMesh& mesh,
                                                        const std::string& name,
                                                        const CallOptions& call) {
  return UploadMesh(mesh.positions(), mesh.triangles(), name, call);
}

absl::StatusOr<v1::MeshInfo> GeodesicClient::UploadMeshBytes(std::string_view bytes,
                                                             const std::string& format,
                                                             const std::string& name,
                                                             const CallOptions& call) {
  v1::MeshUploadHeader header;
  header.set_name(name);
  header.mutable_file()->set_format(format);
  header.mutable_file()->set_size_bytes(bytes.size());
  return WithRetry("", call, [&] { return Upload(header, {}, {}, bytes, "", call); });
}

absl::StatusOr<v1::MeshInfo> GeodesicClient::UploadMeshFile(const std::string& path,
                                                            const std::string& name,
                                                            const CallOptions& call) {
  const std::size_t dot = path.rfind('.');
  const std::size_t slash = path.find_last_of('/');
  std::string format;
  if (dot != std::string::npos && (slash == std::string::npos || dot > slash)) {
    format = absl::AsciiStrToLower(path.substr(dot + 1));
  }
  if (!IsSupportedMeshFormat(format)) {
    return absl::InvalidArgumentError(absl::StrCat("cannot tell the mesh format of \"", path,
                                                   "\" (expected .obj, .off, .ply or .stl)"));
  }
  ASSIGN_OR_RETURN(const std::string bytes, ReadFileBytes(path));
  return UploadMeshBytes(bytes, format, name, call);
}

template <typename Request, typename Response>
absl::StatusOr<Response> GeodesicClient::Unary(grpc::Status (v1::GeodesicService::Stub::*method)(
                                                   grpc::ClientContext*, const Request&, Response*),
                                               const Request& request, const CallOptions& call,
                                               const std::string& mesh_id) {
  grpc::ClientContext context;
  Prepare(&context, call, mesh_id);
  internal::CancellerScope canceller_scope(call.canceller, &context);
  Response response;
  const grpc::Status status = (stub_.get()->*method)(&context, request, &response);
  if (!status.ok()) return FromGrpcStatus(status);
  return response;
}

absl::StatusOr<v1::MeshInfo> GeodesicClient::GetMeshInfo(const std::string& mesh_id,
                                                         const CallOptions& call) {
  v1::GetMeshInfoRequest request;
  request.set_mesh_id(mesh_id);
  return WithRetry(mesh_id, call, [&] {
    return Unary(&v1::GeodesicService::Stub::GetMeshInfo, request, call, mesh_id);
  });
}

absl::StatusOr<v1::ListMeshesResponse> GeodesicClient::ListMeshes(const CallOptions& call) {
  return WithRetry("", call, [&] {
    return Unary(&v1::GeodesicService::Stub::ListMeshes, v1::ListMeshesRequest(), call);
  });
}

absl::StatusOr<v1::ListMeshesResponse> GeodesicClient::ListMeshesPage(std::uint32_t page_size,
                                                                      const std::string& page_token,
                                                                      const CallOptions& call) {
  v1::ListMeshesRequest request;
  request.set_page_size(page_size);
  request.set_page_token(page_token);
  return WithRetry("", call,
                   [&] { return Unary(&v1::GeodesicService::Stub::ListMeshes, request, call); });
}

absl::StatusOr<v1::ListMeshesResponse> GeodesicClient::ListAllMeshes(const CallOptions& call) {
  v1::ListMeshesResponse all;
  std::string token;
  do {
    ASSIGN_OR_RETURN(v1::ListMeshesResponse page, ListMeshesPage(kListPageSize, token, call));
    // Tokens are mesh ids in increasing order; one that does not advance would loop forever.
    if (!page.next_page_token().empty() && page.next_page_token() <= token) {
      return absl::InternalError(absl::StrCat("the server's page token '",
                                              page.next_page_token().substr(0, 64),
                                              "' does not advance past '", token, "'"));
    }
    token = page.next_page_token();
    for (v1::MeshInfo& info : *page.mutable_meshes()) *all.add_meshes() = std::move(info);
    all.set_cache_bytes_used(page.cache_bytes_used());
    all.set_cache_bytes_budget(page.cache_bytes_budget());
  } while (!token.empty());
  return all;
}

absl::StatusOr<std::uint64_t> GeodesicClient::DeleteMesh(const std::string& mesh_id,
                                                         const CallOptions& call) {
  v1::DeleteMeshRequest request;
  request.set_mesh_id(mesh_id);
  // Never retried: a second attempt after a delete that did happen would answer NOT_FOUND.
  kept_->Forget(mesh_id);
  absl::StatusOr<v1::DeleteMeshResponse> response =
      Unary(&v1::GeodesicService::Stub::DeleteMesh, request, call, mesh_id);
  if (!response.ok()) return response.status();
  return response->freed_bytes();
}

absl::StatusOr<TriangleMesh> GeodesicClient::GetMeshGeometry(const std::string& mesh_id,
                                                             const CallOptions& call,
                                                             MeshGeometry which) {
  return WithRetry(mesh_id, call, [&] { return GetMeshGeometryOnce(mesh_id, call, which); });
}

absl::StatusOr<TriangleMesh> GeodesicClient::GetMeshGeometryOnce(const std::string& mesh_id,
                                                                 const CallOptions& call,
                                                                 MeshGeometry which) {
  grpc::ClientContext context;
  Prepare(&context, call, mesh_id);
  internal::CancellerScope canceller_scope(call.canceller, &context);
  v1::GetMeshInfoRequest request;
  request.set_mesh_id(mesh_id);
  request.set_filled(which == MeshGeometry::kFilled);
  std::unique_ptr<grpc::ClientReader<v1::MeshChunk>> reader =
      stub_->GetMeshGeometry(&context, request);
  std::vector<double> coordinates;
  std::vector<VertexId> indices;
  v1::MeshChunk chunk;
  while (reader->Read(&chunk)) {
    if (chunk.has_header() && chunk.header().has_raw()) {
      coordinates.reserve(3 * chunk.header().raw().num_vertices());
      indices.reserve(3 * chunk.header().raw().num_faces());
    }
    coordinates.insert(coordinates.end(), chunk.positions().begin(), chunk.positions().end());
    indices.insert(indices.end(), chunk.triangles().begin(), chunk.triangles().end());
  }
  const grpc::Status status = reader->Finish();
  if (!status.ok()) return FromGrpcStatus(status);
  if (coordinates.size() % 3 != 0 || indices.size() % 3 != 0) {
    return absl::DataLossError("mesh geometry stream ended inside a vertex or face");
  }
  std::vector<Vec3> positions(coordinates.size() / 3);
  for (std::size_t v = 0; v < positions.size(); ++v) {
    positions[v] = {coordinates[3 * v], coordinates[3 * v + 1], coordinates[3 * v + 2]};
  }
  std::vector<Triangle> triangles(indices.size() / 3);
  for (std::size_t f = 0; f < triangles.size(); ++f) {
    triangles[f] = {indices[3 * f], indices[3 * f + 1], indices[3 * f + 2]};
  }
  return TriangleMesh::Create(std::move(positions), std::move(triangles));
}

absl::StatusOr<RemoteDistanceResult> GeodesicClient::ComputeDistance(
    const RemoteDistanceRequest& request, const CallOptions& call) {
  return WithRetry(request.mesh_id, call, [&] { return ComputeDistanceOnce(request, call); });
}

absl::StatusOr<RemoteDistanceResult> GeodesicClient::ComputeDistanceOnce(
    const RemoteDistanceRequest& request, const CallOptions& call) {
  grpc::ClientContext context;
  Prepare(&context, call, request.mesh_id);
  internal::CancellerScope canceller_scope(call.canceller, &context);
  std::unique_ptr<grpc::ClientReader<v1::DistanceChunk>> reader =
      stub_->ComputeDistance(&context, ToProto(request));
  PartialResult partial;
  v1::DistanceChunk chunk;
  absl::Status stream_status;
  while (reader->Read(&chunk)) {
    if (stream_status.ok()) stream_status = partial.Absorb(chunk);
  }
  const grpc::Status status = reader->Finish();
  if (!status.ok()) return FromGrpcStatus(status);
  if (!stream_status.ok()) return stream_status;
  RETURN_IF_ERROR(CheckComplete(partial.result, partial.received, partial.any_chunk));
  return std::move(partial.result);
}

absl::StatusOr<RemoteDistanceMatrix> GeodesicClient::ComputeDistanceMatrix(
    const RemoteDistanceRequest& request, const CallOptions& call) {
  return WithRetry(request.mesh_id, call, [&] { return ComputeDistanceMatrixOnce(request, call); });
}

absl::StatusOr<RemoteDistanceMatrix> GeodesicClient::ComputeDistanceMatrixOnce(
    const RemoteDistanceRequest& request, const CallOptions& call) {
  grpc::ClientContext context;
  Prepare(&context, call, request.mesh_id);
  internal::CancellerScope canceller_scope(call.canceller, &context);
  v1::DistanceMatrixRequest matrix_request;
  *matrix_request.mutable_request() = ToProto(request);
  std::unique_ptr<grpc::ClientReader<v1::DistanceMatrixChunk>> reader =
      stub_->ComputeDistanceMatrix(&context, matrix_request);
  std::vector<PartialResult> rows(request.sources.size());
  std::vector<std::uint8_t> row_done(rows.size(), 0);
  absl::Status stream_status;
  v1::DistanceMatrixChunk message;
  while (reader->Read(&message)) {
    if (!stream_status.ok()) continue;
    if (message.row() >= rows.size() || row_done[message.row()]) {
      stream_status = absl::DataLossError(
          absl::StrCat("matrix chunk for row ", message.row(), " of ", rows.size(),
                       row_done.size() > message.row() ? ", after its end" : ""));
      continue;
    }
    stream_status = rows[message.row()].Absorb(message.chunk());
    row_done[message.row()] = message.done();
  }
  const grpc::Status status = reader->Finish();
  if (!status.ok()) return FromGrpcStatus(status);
  if (!stream_status.ok()) return stream_status;
  RemoteDistanceMatrix matrix;
  matrix.rows = rows.size();
  matrix.columns = request.targets.size();
  matrix.values.reserve(matrix.rows * matrix.columns);
  for (std::size_t row = 0; row < rows.size(); ++row) {
    if (!row_done[row]) return absl::DataLossError(absl::StrCat("no end for matrix row ", row));
    RETURN_IF_ERROR(CheckComplete(rows[row].result, rows[row].received, rows[row].any_chunk));
    const std::vector<double>& values = rows[row].result.distance;
    if (values.size() != matrix.columns) {
      return absl::DataLossError(absl::StrCat("matrix row ", row, " has ", values.size(),
                                              " values for ", matrix.columns, " targets"));
    }
    matrix.values.insert(matrix.values.end(), values.begin(), values.end());
  }
  return matrix;
}

absl::StatusOr<RemotePaths> GeodesicClient::ComputePaths(const RemoteDistanceRequest& request,
                                                         const CallOptions& call) {
  return WithRetry(request.mesh_id, call, [&] { return ComputePathsOnce(request, call); });
}

absl::StatusOr<RemotePaths> GeodesicClient::ComputePathsOnce(const RemoteDistanceRequest& request,
                                                             const CallOptions& call) {
  grpc::ClientContext context;
  Prepare(&context, call, request.mesh_id);
  internal::CancellerScope canceller_scope(call.canceller, &context);
  v1::PathRequest path_request;
  *path_request.mutable_request() = ToProto(request);
  std::unique_ptr<grpc::ClientReader<v1::PathChunk>> reader =
      stub_->ComputePath(&context, path_request);
  RemotePaths result;
  absl::Status stream_status;
  bool summarized = false;
  v1::PathChunk message;
  while (reader->Read(&message)) {
    if (!stream_status.ok()) continue;
    if (message.has_summary()) {
      summarized = true;
      result.reference_cache_hit = message.summary().reference_cache_hit();
      result.compute_ms = message.summary().compute_ms();
      result.queue_ms = message.summary().queue_ms();
      absl::StatusOr<DistanceMethod> method = service::FromProto(message.summary().method());
      if (method.ok()) result.method = *method;
    }
    if (message.target() != result.paths.size()) {
      stream_status = absl::DataLossError(absl::StrCat(
          "path for target ", message.target(), " where ", result.paths.size(), " was expected"));
      continue;
    }
    result.paths.push_back(service::FromProto(message.path()));
  }
  const grpc::Status status = reader->Finish();
  if (!status.ok()) return FromGrpcStatus(status);
  if (!stream_status.ok()) return stream_status;
  if (!summarized || result.paths.size() != request.targets.size()) {
    return absl::DataLossError(absl::StrCat("received ", result.paths.size(), " paths for ",
                                            request.targets.size(), " targets"));
  }
  return result;
}

absl::StatusOr<std::vector<absl::StatusOr<RemoteDistanceResult>>> GeodesicClient::BatchCompute(
    std::span<const RemoteDistanceRequest> requests, const CallOptions& call) {
  // Route by mesh id when the whole batch is on one mesh.
  std::string batch_mesh_id = requests.empty() ? "" : requests.front().mesh_id;
  for (const RemoteDistanceRequest& request : requests) {
    if (request.mesh_id != batch_mesh_id) batch_mesh_id.clear();
  }
  for (int attempt = 1;; ++attempt) {
    absl::StatusOr<std::vector<absl::StatusOr<RemoteDistanceResult>>> results = WithRetry(
        batch_mesh_id, call, [&] { return BatchComputeOnce(requests, batch_mesh_id, call); });
    if (!results.ok() || attempt >= options_.retry.max_attempts ||
        !options_.retry.reupload_on_not_found) {
      return results;
    }
    // A missing mesh fails its requests, not the call: upload those meshes again and repeat.
    std::set<std::string> missing;
    for (std::size_t i = 0; i < results->size(); ++i) {
      if ((*results)[i].status().code() == absl::StatusCode::kNotFound) {
        missing.insert(requests[i].mesh_id);
      }
    }
    bool reuploaded = false;
    for (const std::string& mesh_id : missing) reuploaded |= Reupload(mesh_id, call);
    if (!reuploaded) return results;
  }
}

absl::StatusOr<std::vector<absl::StatusOr<RemoteDistanceResult>>> GeodesicClient::BatchComputeOnce(
    std::span<const RemoteDistanceRequest> requests, const std::string& batch_mesh_id,
    const CallOptions& call) {
  grpc::ClientContext context;
  Prepare(&context, call, batch_mesh_id);
  internal::CancellerScope canceller_scope(call.canceller, &context);
  v1::BatchComputeRequest batch;
  for (const RemoteDistanceRequest& request : requests) *batch.add_requests() = ToProto(request);
  std::unique_ptr<grpc::ClientReader<v1::BatchComputeChunk>> reader =
      stub_->BatchCompute(&context, batch);

  struct Partial : PartialResult {
    std::optional<absl::Status> final_status;
  };
  std::vector<Partial> partial(requests.size());
  absl::Status stream_status;
  v1::BatchComputeChunk message;
  while (reader->Read(&message)) {
    if (!stream_status.ok()) continue;
    if (message.request_index() >= partial.size()) {
      stream_status =
          absl::DataLossError(absl::StrCat("result tagged with request ", message.request_index(),
                                           " of a batch of ", partial.size()));
      continue;
    }
    Partial& p = partial[message.request_index()];
    if (p.final_status.has_value()) {
      stream_status = absl::DataLossError(
          absl::StrCat("chunk for request ", message.request_index(), " after its end"));
      continue;
    }
    if (message.has_chunk()) {
      absl::Status absorbed = p.Absorb(message.chunk());
      if (!absorbed.ok()) p.final_status = absorbed;
    }
    if (message.done() && !p.final_status.has_value()) {
      absl::Status status(static_cast<absl::StatusCode>(message.status_code()),
                          message.status_message());
      if (status.ok()) status = CheckComplete(p.result, p.received, p.any_chunk);
      p.final_status = status;
    }
  }
  const grpc::Status status = reader->Finish();
  if (!status.ok()) return FromGrpcStatus(status);
  if (!stream_status.ok()) return stream_status;

  std::vector<absl::StatusOr<RemoteDistanceResult>> results;
  results.reserve(partial.size());
  for (std::size_t i = 0; i < partial.size(); ++i) {
    if (!partial[i].final_status.has_value()) {
      results.emplace_back(absl::DataLossError(absl::StrCat("no result for request ", i)));
    } else if (!partial[i].final_status->ok()) {
      results.emplace_back(*partial[i].final_status);
    } else {
      results.emplace_back(std::move(partial[i].result));
    }
  }
  return results;
}

absl::StatusOr<ServingStatus> GeodesicClient::CheckHealth(const std::string& service,
                                                          const CallOptions& call) {
  grpc::ClientContext context;
  Prepare(&context, call);
  internal::CancellerScope canceller_scope(call.canceller, &context);
  std::unique_ptr<grpc::health::v1::Health::Stub> health =
      grpc::health::v1::Health::NewStub(channel_);
  grpc::health::v1::HealthCheckRequest request;
  request.set_service(service);
  grpc::health::v1::HealthCheckResponse response;
  const grpc::Status status = health->Check(&context, request, &response);
  if (!status.ok()) return FromGrpcStatus(status);
  switch (response.status()) {
    case grpc::health::v1::HealthCheckResponse::SERVING:
      return ServingStatus::kServing;
    case grpc::health::v1::HealthCheckResponse::NOT_SERVING:
      return ServingStatus::kNotServing;
    case grpc::health::v1::HealthCheckResponse::SERVICE_UNKNOWN:
      return ServingStatus::kServiceUnknown;
    default:
      return ServingStatus::kUnknown;
  }
}

}  // namespace geodesic::client
