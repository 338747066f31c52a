// A running geodesic server: the gRPC server with the GeodesicService, the health service and
// reflection, on a pool of compute workers. Used by the geodesic-server executable and, in
// process, by the tests and the load benchmark.
#pragma once

#include <cstddef>
#include <iosfwd>
#include <memory>
#include <mutex>
#include <string>

#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "server/geodesic_service.h"
#include "server/metrics_endpoint.h"

namespace grpc {
class Server;
}

namespace geodesic::service {

struct ServerOptions {
  // HOST:PORT to listen on; port 0 picks a free port (see GeodesicServer::port()).
  std::string listen_address = "127.0.0.1:50051";
  // Compute threads (TBB arena size). 0 means one per hardware thread.
  int workers = 0;
  ServiceConfig service;
  // Largest message the server accepts (--max-message-bytes); a bigger one fails with
  // RESOURCE_EXHAUSTED. Uploads and results are chunked at about 1 MiB, so this only matters for
  // a request with very many sources (about 30 bytes each).
  int max_receive_message_bytes = 16 << 20;
  // On Shutdown: how long running calls may take to finish before they are cancelled.
  absl::Duration drain_timeout = absl::Seconds(30);
  // Where the per-request lines go; nullptr turns them off.
  std::ostream* log = nullptr;
  // Where start-up events go (meshes loaded from the store, files skipped); nullptr: nowhere.
  std::ostream* event_log = nullptr;

  // --store DIR: the durable mesh store (server/mesh_store.h); empty keeps meshes in memory only.
  // Start loads every mesh in it before serving.
  std::string store_directory;
  // --store-shared: several servers share store_directory (StoreSharing::kShared).
  bool store_shared = false;
  // --tls-cert / --tls-key: PEM files; both or neither. Without them the port is plaintext.
  std::string tls_cert_file;
  std::string tls_key_file;
  // --auth-token-file: when set, its token (common/auth_token.h) replaces service.auth_token.
  std::string auth_token_file;
  // --metrics-listen HOST:PORT: serve Prometheus metrics over HTTP there (server/
  // metrics_endpoint.h; port 0 picks a free port, see metrics_port()). Empty: no endpoint and
  // no per-call counting.
  std::string metrics_listen_address;
};

class GeodesicServer {
 public:
  // Loads the store, binds, starts serving and reports SERVING on the health service (overall
  // and for "geodesic.v1.GeodesicService"). Unavailable when the address cannot be bound;
  // InvalidArgument for bad options or unusable TLS or token files; FailedPrecondition for a
  // store directory that cannot be used.
  static absl::StatusOr<std::unique_ptr<GeodesicServer>> Start(const ServerOptions& options);

  // Shuts down (see Shutdown) if still running.
  ~GeodesicServer();

  GeodesicServer(const GeodesicServer&) = delete;
  GeodesicServer& operator=(const GeodesicServer&) = delete;

  // The bound port and "host:port" to connect to.
  int port() const { return port_; }
  const std::string& address() const { return address_; }
  int workers() const { return pool_->num_threads(); }
  // The metrics endpoint's bound port and "host:port"; 0 and empty without one.
  int metrics_port() const;
  const std::string& metrics_address() const { return metrics_address_; }

  // Graceful shutdown: health turns NOT_SERVING, no new calls are accepted, running calls get
  // up to drain_timeout to finish (then they are cancelled, which stops their marches), and the
  // workers are drained. Thread-safe and idempotent; returns when done.
  void Shutdown();
  // Blocks until Shutdown has completed (from another thread or a signal handler thread).
  void Wait();

  ServiceStats stats() const { return service_->stats(); }
  // What Start found in the store (all zero without one).
  const StoreLoadReport& store_report() const { return store_report_; }
  bool uses_tls() const { return uses_tls_; }
  // Worker tasks queued or running (uploads being prepared, distance computations).
  std::size_t tasks_in_flight() const { return pool_->in_flight(); }

 private:
  GeodesicServer() = default;

  ServerOptions options_;
  std::unique_ptr<RequestLog> log_;
  std::unique_ptr<MeshStore> store_;
  StoreLoadReport store_report_;
  bool uses_tls_ = false;
  std::unique_ptr<WorkerPool> pool_;
  std::unique_ptr<GeodesicServiceImpl> service_;
  // Declared after the service it samples, so it stops before the service goes.
  std::unique_ptr<MetricsEndpoint> metrics_;
  std::string metrics_address_;
  std::unique_ptr<grpc::Server> server_;
  int port_ = 0;
  std::string address_;

  std::mutex shutdown_mutex_;
  bool shut_down_ = false;
};

// Parses "HOST:PORT" (IPv6 hosts in brackets); InvalidArgument naming the problem.
absl::Status ValidateListenAddress(const std::string& address);

}  // namespace geodesic::service
