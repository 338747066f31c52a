// C++ client for geodesic.v1.GeodesicService.
//
// Every call has a deadline (ClientOptions::timeout unless CallOptions overrides it), uploads
// and results are chunked so mesh size is never bounded by gRPC's message limit, and every
// result is an absl::StatusOr carrying the server's status code and message unchanged.
//
//   auto client = geodesic::client::GeodesicClient::Connect("127.0.0.1:50051");
//   absl::StatusOr<geodesic::v1::MeshInfo> info = client->UploadMeshFile("bunny.obj");
//   geodesic::client::RemoteDistanceRequest request;
//   request.mesh_id = info->mesh_id();
//   request.sources = {geodesic::SurfacePoint::AtVertex(0)};
//   absl::StatusOr<geodesic::client::RemoteDistanceResult> result =
//       client->ComputeDistance(request);
//
// A client is thread-safe: any number of threads may issue calls on one instance.
//
// Under ClientOptions::retry (off by default), uploads, GetMeshInfo, ListMeshes,
// GetMeshGeometry, the distance calls and ComputePaths are tried again after UNAVAILABLE, and
// the calls that name a mesh upload it again after NOT_FOUND and repeat (see RetryPolicy).
// DeleteMesh and CheckHealth are never retried.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "core/fast_marching.h"
#include "core/geodesic_path.h"
#include "core/prepared_mesh.h"
#include "core/surface_point.h"
#include "core/triangle_mesh.h"
#include "geodesic/v1/geodesic.grpc.pb.h"

namespace grpc {
class Channel;
class ClientContext;
}  // namespace grpc

namespace geodesic::client {

// Every call that names a mesh (and every raw-array upload, whose id the client computes before
// sending) carries the mesh id in this metadata entry, so a load balancer in front of several
// servers can hash on it and send each mesh's queries to the replica that caches it
// (docs/service.md, "Several replicas").
inline constexpr char kMeshIdMetadataKey[] = "x-mesh-id";

// Opt-in: what the client does by itself when a call fails in a way another attempt can mend,
// for clients of several replicas behind a balancer (docs/service.md, "Several replicas").
// Off by default (max_attempts 1): every failure is returned as it came.
struct RetryPolicy {
  // Attempts of one call, the first included; 1 turns the policy off.
  int max_attempts = 1;
  // UNAVAILABLE (the server, or the replica behind a balancer, went away or is draining) is
  // tried again after a pause that doubles from initial_backoff up to max_backoff, and so is
  // CANCELLED that the caller's CallCanceller did not cause (a proxy resetting the stream of a
  // replica that went away). Each attempt has the call's whole timeout.
  absl::Duration initial_backoff = absl::Milliseconds(50);
  absl::Duration max_backoff = absl::Seconds(2);
  // NOT_FOUND for the mesh a call names (the replica that held it was lost or restarted, or
  // the mesh moved to another one): upload the mesh again and repeat the call. The mesh comes
  // from `mesh_provider` when it is set and returns one, otherwise from the meshes this client
  // uploaded as arrays under the policy, of which it keeps copies up to keep_uploaded_bytes
  // (24 bytes per vertex and 12 per face; the least recently used are dropped first; 0 keeps
  // none). DeleteMesh through this client forgets its copy, so a deleted mesh is not brought
  // back by this client; one deleted by another client is.
  bool reupload_on_not_found = true;
  std::size_t keep_uploaded_bytes = std::size_t{256} << 20;
  std::function<std::optional<TriangleMesh>(const std::string& mesh_id)> mesh_provider;
};

// What the retry policy has done so far (GeodesicClient::retry_stats).
struct RetryStats {
  std::uint64_t retries = 0;    // attempts after an UNAVAILABLE
  std::uint64_t reuploads = 0;  // meshes uploaded again after a NOT_FOUND
};

struct ClientOptions {
  // Deadline of every call, counted from its start.
  absl::Duration timeout = absl::Seconds(60);
  // Payload bytes per upload message (well under gRPC's default 4 MiB limit).
  std::size_t upload_chunk_bytes = std::size_t{1} << 20;
  // Largest message the client accepts.
  int max_receive_message_bytes = 64 << 20;
  // TLS: when true the channel is TLS, verifying the server against `tls_ca_pem` (PEM roots;
  // empty: the system's roots). The server's certificate must name the host of the address
  // (for "127.0.0.1:port" an IP subjectAltName). See UseTlsCaFile.
  bool use_tls = false;
  std::string tls_ca_pem;
  // When not empty, every call carries "authorization: Bearer <auth_token>" (servers started
  // with --auth-token-file require it). See UseAuthTokenFile.
  std::string auth_token;
  // Retries and re-uploads, off by default (see RetryPolicy).
  RetryPolicy retry;
};

// Sets `options` to TLS with the CA certificate(s) in the PEM file; InvalidArgument naming the
// file when it holds no certificate, the file's error when it cannot be read.
absl::Status UseTlsCaFile(const std::string& path, ClientOptions* options);
// Sets the bearer token from a token file (its contents without surrounding whitespace), the
// same format the server reads; errors name the file, never the token.
absl::Status UseAuthTokenFile(const std::string& path, ClientOptions* options);

namespace internal {
class CancellerScope;
class KeptMeshes;
}  // namespace internal
class GeodesicClient;

// Cancels the call it is attached to (see CallOptions) from any thread. A canceller is reusable:
// Cancel affects only the call running at that moment.
class CallCanceller {
 public:
  void Cancel();

 private:
  friend class internal::CancellerScope;
  friend class GeodesicClient;
  void Attach(grpc::ClientContext* context);
  void Detach();
  // Whether Cancel reached the call attached last (the retry policy never repeats those).
  bool cancelled_attached_call();
  std::mutex mutex_;
  grpc::ClientContext* context_ = nullptr;
  bool cancelled_ = false;
};

struct CallOptions {
  // Overrides ClientOptions::timeout for this call when positive.
  absl::Duration timeout = absl::ZeroDuration();
  // When set, canceller->Cancel() from another thread cancels this call.
  CallCanceller* canceller = nullptr;
};

// A query's options (method, lambda, max_distance: core/distance_query.h) on a stored mesh.
struct RemoteDistanceRequest : DistanceOptions {
  std::string mesh_id;
  std::vector<SurfacePoint> sources;
  // Also return the shadow mask: for open-boundary the re-marched shadow region, for FMM the
  // reference field's boundary shadow (all zeros on a closed mesh).
  bool return_shadow = false;
  std::uint32_t values_per_chunk = 0;  // 0: the server's default
  // When not empty: the values at these points only, in order (the march stops once they are
  // final; docs/service.md). A matrix's columns.
  std::vector<SurfacePoint> targets;
  // How the values travel: VALUE_ENCODING_FLOAT64_LE packs the same doubles as bytes;
  // VALUE_ENCODING_FLOAT32_LE rounds them to float (half the bytes).
  v1::ValueEncoding value_encoding = v1::VALUE_ENCODING_REPEATED_DOUBLE;
};

struct RemoteDistanceResult {
  // The same values (bit for bit, unless sent as float32) as PreparedMesh::Compute for the
  // same query: one per vertex, or one per target in target order.
  std::vector<double> distance;
  std::vector<std::uint8_t> shadow;  // one 0/1 per value, when requested
  std::size_t num_vertices = 0;      // the mesh's
  std::size_t unreached_count = 0;
  std::size_t shadow_count = 0;
  std::size_t corrected_count = 0;
  DistanceMethod method = DistanceMethod::kOpenBoundary;
  bool reference_cache_hit = false;  // the reference field came from the server's cache
  double compute_ms = 0;             // on the server's worker
  double queue_ms = 0;               // waiting for a worker
};

// A sources x targets matrix: values[row * columns + column] is the distance from source `row`
// to target `column` (ComputeDistance of that source alone at the targets, bit for bit).
struct RemoteDistanceMatrix {
  std::size_t rows = 0;
  std::size_t columns = 0;
  std::vector<double> values;
};

// The geodesic path from each target of a request back to its nearest source, in target order
// (core/geodesic_path.h), as the server traced them.
struct RemotePaths {
  std::vector<GeodesicPath> paths;
  DistanceMethod method = DistanceMethod::kOpenBoundary;
  bool reference_cache_hit = false;
  double compute_ms = 0;  // the field and the paths, on the server's worker
  double queue_ms = 0;
};

// True for a well-formed mesh id (32 lower-case hex digits), so tools can reject a typo before
// calling the server.
bool IsWellFormedMeshId(std::string_view id);

enum class ServingStatus { kUnknown, kServing, kNotServing, kServiceUnknown };
std::string_view ServingStatusName(ServingStatus status);  // "SERVING", "NOT_SERVING", ...

// Which arrays GetMeshGeometry returns.
enum class MeshGeometry { kAsUploaded, kFilled };

class GeodesicClient {
 public:
  // A client on a channel to "host:port", plaintext or TLS as `options` say. Connecting
  // happens on the first call, so an unreachable server (or a failed TLS handshake) shows up as
  // UNAVAILABLE from that call.
  static std::unique_ptr<GeodesicClient> Connect(const std::string& address,
                                                 const ClientOptions& options = {});
  GeodesicClient(std::shared_ptr<grpc::Channel> channel, const ClientOptions& options);
  ~GeodesicClient();

  // Uploads vertex and face arrays; returns the stored mesh's info (its id is content-derived;
  // already_stored tells whether the server had it).
  absl::StatusOr<v1::MeshInfo> UploadMesh(std::span<const Vec3> positions,
                                          std::span<const Triangle> triangles,
                                          const std::string& name = "",
                                          const CallOptions& call = {});
  absl::StatusOr<v1::MeshInfo> UploadMesh(const TriangleMesh& mesh, const std::string& name = "",
                                          const CallOptions& call = {});
  // Uploads a file's bytes for the server to parse; `format` is "obj", "off", "ply" or "stl".
  // The id is not known before the server parses the file, so this upload carries no routing
  // metadata; behind a hashing load balancer, load the file and upload its arrays instead.
  absl::StatusOr<v1::MeshInfo> UploadMeshBytes(std::string_view bytes, const std::string& format,
                                               const std::string& name = "",
                                               const CallOptions& call = {});
  // Reads the file and uploads its bytes, the format taken from the extension (see
  // UploadMeshBytes). NotFound when the file cannot be read, InvalidArgument for an unsupported
  // extension.
  absl::StatusOr<v1::MeshInfo> UploadMeshFile(const std::string& path, const std::string& name = "",
                                              const CallOptions& call = {});

  absl::StatusOr<v1::MeshInfo> GetMeshInfo(const std::string& mesh_id,
                                           const CallOptions& call = {});
  // Every mesh in one response, most recently used first (page_size 0). RESOURCE_EXHAUSTED
  // when the server holds more than one response may carry: ListAllMeshes has no such limit.
  absl::StatusOr<v1::ListMeshesResponse> ListMeshes(const CallOptions& call = {});
  // Every mesh, in id order, fetched page by page (each call gets `call`'s deadline); the
  // cache figures are the last page's.
  absl::StatusOr<v1::ListMeshesResponse> ListAllMeshes(const CallOptions& call = {});
  // One page of at most page_size (> 0) meshes in id order, after the page whose
  // next_page_token is `page_token` (empty: the first page).
  absl::StatusOr<v1::ListMeshesResponse> ListMeshesPage(std::uint32_t page_size,
                                                        const std::string& page_token,
                                                        const CallOptions& call = {});
  // Returns the bytes the server freed.
  absl::StatusOr<std::uint64_t> DeleteMesh(const std::string& mesh_id,
                                           const CallOptions& call = {});

  // The stored mesh, rebuilt from the server's arrays (e.g. to write a result as PLY); or, with
  // MeshGeometry::kFilled, the mesh with its holes filled (the mesh's vertices and faces first,
  // in order), as `geodesic fill` writes it locally. The server builds the fills on first need.
  absl::StatusOr<TriangleMesh> GetMeshGeometry(const std::string& mesh_id,
                                               const CallOptions& call = {},
                                               MeshGeometry which = MeshGeometry::kAsUploaded);

  absl::StatusOr<RemoteDistanceResult> ComputeDistance(const RemoteDistanceRequest& request,
                                                       const CallOptions& call = {});
  // One result (or that request's error) per request, in request order. The outer status is
  // the call's own: empty or oversized batch, cancellation, deadline, transport.
  absl::StatusOr<std::vector<absl::StatusOr<RemoteDistanceResult>>> BatchCompute(
      std::span<const RemoteDistanceRequest> requests, const CallOptions& call = {});

  // The distance from each of request.sources to each of request.targets (required), one march
  // per source on the server's workers; the other fields apply to every row.
  absl::StatusOr<RemoteDistanceMatrix> ComputeDistanceMatrix(const RemoteDistanceRequest& request,
                                                             const CallOptions& call = {});

  // The path from each of request.targets (required) to its nearest of request.sources, along
  // the field of request.method; return_shadow, values_per_chunk and value_encoding do not
  // apply.
  absl::StatusOr<RemotePaths> ComputePaths(const RemoteDistanceRequest& request,
                                           const CallOptions& call = {});

  // grpc.health.v1 Check; `service` empty for the server as a whole.
  absl::StatusOr<ServingStatus> CheckHealth(const std::string& service = "",
                                            const CallOptions& call = {});

  const ClientOptions& options() const { return options_; }
  RetryStats retry_stats() const;

 private:
  // Runs `attempt` under the retry policy: again after UNAVAILABLE, and after NOT_FOUND once
  // the mesh `mesh_id` (when not empty) has been uploaded again.
  template <typename Attempt>
  auto WithRetry(const std::string& mesh_id, const CallOptions& call, Attempt attempt)
      -> decltype(attempt());
  // Pauses before the next attempt, or false when the policy allows none.
  bool BackOff(int attempt, absl::Duration* backoff);
  // Uploads the mesh again from the provider or the kept copies; false when neither has it.
  bool Reupload(const std::string& mesh_id, const CallOptions& call);
  absl::StatusOr<TriangleMesh> GetMeshGeometryOnce(const std::string& mesh_id,
                                                   const CallOptions& call, MeshGeometry which);
  absl::StatusOr<RemoteDistanceResult> ComputeDistanceOnce(const RemoteDistanceRequest& request,
                                                           const CallOptions& call);
  absl::StatusOr<RemoteDistanceMatrix> ComputeDistanceMatrixOnce(
      const RemoteDistanceRequest& request, const CallOptions& call);
  absl::StatusOr<std::vector<absl::StatusOr<RemoteDistanceResult>>> BatchComputeOnce(
      std::span<const RemoteDistanceRequest> requests, const std::string& batch_mesh_id,
      const CallOptions& call);
  absl::StatusOr<RemotePaths> ComputePathsOnce(const RemoteDistanceRequest& request,
                                               const CallOptions& call);
  absl::StatusOr<v1::MeshInfo> UploadArrays(std::span<const Vec3> positions,
                                            std::span<const Triangle> triangles,
                                            const std::string& name, const std::string& mesh_id,
                                            const CallOptions& call);
  // Sets the deadline, and the routing metadata when `mesh_id` is not empty.
  void Prepare(grpc::ClientContext* context, const CallOptions& call,
               const std::string& mesh_id = "") const;
  // One unary call with the deadline, routing metadata and canceller of `call`.
  template <typename Request, typename Response>
  absl::StatusOr<Response> Unary(grpc::Status (v1::GeodesicService::Stub::*method)(
                                     grpc::ClientContext*, const Request&, Response*),
                                 const Request& request, const CallOptions& call,
                                 const std::string& mesh_id = "");
  absl::StatusOr<v1::MeshInfo> Upload(const v1::MeshUploadHeader& header,
                                      std::span<const Vec3> positions,
                                      std::span<const Triangle> triangles, std::string_view bytes,
                                      const std::string& mesh_id, const CallOptions& call);

  std::shared_ptr<grpc::Channel> channel_;
  ClientOptions options_;
  std::unique_ptr<v1::GeodesicService::Stub> stub_;
  std::unique_ptr<internal::KeptMeshes> kept_;  // the uploads kept for re-uploading
  std::atomic<std::uint64_t> retries_{0};
  std::atomic<std::uint64_t> reuploads_{0};
};

// The proto form of a request, as the client sends it (exposed for tools that build batches).
v1::DistanceRequest ToProto(const RemoteDistanceRequest& request);

}  // namespace geodesic::client
