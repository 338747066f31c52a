#include "server/geodesic_server.h"

#include <sys/stat.h>

#include <chrono>
#include <thread>
#include <utility>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "common/auth_token.h"
#include "common/tls_files.h"
#include "core/status_macros.h"
#include "grpcpp/ext/proto_server_reflection_plugin.h"
#include "grpcpp/grpcpp.h"
#include "grpcpp/health_check_service_interface.h"
#include "grpcpp/security/server_credentials.h"

namespace geodesic::service {
namespace {

constexpr char kServiceName[] = "geodesic.v1.GeodesicService";

// Splits "host:port" at the last colon; the host may be "[::1]".
bool SplitHostPort(const std::string& address, std::string* host, std::string* port) {
  const std::size_t colon = address.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == address.size()) return false;
  *host = address.substr(0, colon);
  *port = address.substr(colon + 1);
  return true;
}

// A file the server reads at start-up must be a regular file: opening a FIFO for reading waits
// for a writer, so one given by mistake would hang the start. (The client reads tokens and CA
// certificates from pipes too; only the server refuses them.) A missing file is left to the
// reader, whose error names it.
absl::Status CheckRegularFile(const char* what, const std::string& path) {
  struct stat info;
  if (path.empty() || ::stat(path.c_str(), &info) != 0 || S_ISREG(info.st_mode)) {
    return absl::OkStatus();
  }
  const char* kind = S_ISDIR(info.st_mode)    ? "a directory"
                     : S_ISFIFO(info.st_mode) ? "a FIFO"
                     : S_ISSOCK(info.st_mode) ? "a socket"
                                              : "a device";
  return absl::InvalidArgumentError(
      absl::StrCat(what, " ", path, " is not a regular file (it is ", kind, ")"));
}

// Plaintext without TLS files; TLS with the certificate and key, checked before use.
absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> MakeServerCredentials(
    const ServerOptions& options) {
  if (options.tls_cert_file.empty() && options.tls_key_file.empty()) {
    return grpc::InsecureServerCredentials();
  }
  if (options.tls_cert_file.empty() || options.tls_key_file.empty()) {
    return absl::InvalidArgumentError(
        "TLS needs both a certificate and a private key (--tls-cert FILE --tls-key FILE)");
  }
  for (const auto& [what, path] : {std::pair{"TLS certificate", &options.tls_cert_file},
                                   std::pair{"TLS private key", &options.tls_key_file}}) {
    if (absl::Status status = CheckRegularFile(what, *path); !status.ok()) return status;
  }
  ASSIGN_OR_RETURN(const PemKeyCertPair pair,
                   ReadPemKeyCertPair(options.tls_cert_file, options.tls_key_file));
  grpc::SslServerCredentialsOptions ssl;
  ssl.pem_key_cert_pairs.push_back({pair.private_key, pair.certificate_chain});
  return grpc::SslServerCredentials(ssl);
}

}  // namespace

absl::Status ValidateListenAddress(const std::string& address) {
  std::string host, port;
  int port_number = 0;
  if (!SplitHostPort(address, &host, &port) || !absl::SimpleAtoi(port, &port_number) ||
      port_number < 0 || port_number > 65535) {
    return absl::InvalidArgumentError(
        absl::StrCat("listen address \"", address, "\" is not HOST:PORT with a port in 0..65535"));
  }
  return absl::OkStatus();
}

absl::StatusOr<std::unique_ptr<GeodesicServer>> GeodesicServer::Start(
    const ServerOptions& options) {
  if (absl::Status status = ValidateListenAddress(options.listen_address); !status.ok()) {
    return status;
  }
  if (!options.metrics_listen_address.empty()) {
    if (absl::Status status = ValidateListenAddress(options.metrics_listen_address); !status.ok()) {
      return absl::InvalidArgumentError(absl::StrCat("metrics: ", status.message()));
    }
  }
  if (options.workers < 0) {
    return absl::InvalidArgumentError(absl::StrCat("workers must be >= 0, got ", options.workers));
  }
  if (options.max_receive_message_bytes <= 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "max_receive_message_bytes must be positive, got ", options.max_receive_message_bytes));
  }
  std::unique_ptr<GeodesicServer> server(new GeodesicServer());
  server->options_ = options;
  ServiceConfig service_config = options.service;
  if (!options.auth_token_file.empty()) {
    if (absl::Status status = CheckRegularFile("auth token file", options.auth_token_file);
        !status.ok()) {
      return status;
    }
    ASSIGN_OR_RETURN(service_config.auth_token, ReadAuthTokenFile(options.auth_token_file));
  }
  absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> credentials =
      MakeServerCredentials(options);
  if (!credentials.ok()) return credentials.status();
  server->uses_tls_ = !options.tls_cert_file.empty();
  if (options.store_shared && options.store_directory.empty()) {
    return absl::InvalidArgumentError("a shared store (--store-shared) needs --store DIR");
  }
  if (!options.store_directory.empty()) {
    // A stored file larger than any mesh within the limits is skipped before it is read.
    ASSIGN_OR_RETURN(
        server->store_,
        MeshStore::Open(options.store_directory,
                        MeshStore::MaxFileBytes(options.service.limits.max_mesh_vertices,
                                                options.service.limits.max_mesh_faces),
                        options.store_shared ? StoreSharing::kShared : StoreSharing::kExclusive));
  }

  const int workers = options.workers > 0
                          ? options.workers
                          : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  server->log_ = std::make_unique<RequestLog>(options.log);
  server->pool_ = std::make_unique<WorkerPool>(workers);
  server->service_ = std::make_unique<GeodesicServiceImpl>(
      service_config, server->pool_.get(), server->log_.get(), server->store_.get());
  if (server->store_ != nullptr) {
    RequestLog events(options.event_log);
    server->store_report_ = server->service_->LoadStore(&events);
    events.Write(RequestLog::Line("event", "store_loaded")
                     .Add("store", options.store_directory)
                     .Add("shared", options.store_shared)
                     .Add("meshes", server->store_report_.loaded)
                     .Add("skipped", server->store_report_.skipped)
                     .Add("temp_files_removed", server->store_report_.temp_files_removed)
                     .Add("ms", server->store_report_.ms));
  }

  if (!options.metrics_listen_address.empty()) {
    GeodesicServiceImpl* service = server->service_.get();
    ASSIGN_OR_RETURN(server->metrics_,
                     MetricsEndpoint::Start(options.metrics_listen_address, service->metrics(),
                                            [service] { return service->stats(); }));
    std::string host, port;
    SplitHostPort(options.metrics_listen_address, &host, &port);
    server->metrics_address_ = absl::StrCat(host, ":", server->metrics_->port());
  }

  // Both are process-wide switches read when a server is built. Without the reflection call
  // the linker drops the plugin (--as-needed) and reflection silently disappears.
  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();

  grpc::ServerBuilder builder;
  builder.AddListeningPort(options.listen_address, *credentials, &server->port_);
  builder.RegisterService(server->service_.get());
  builder.SetMaxReceiveMessageSize(options.max_receive_message_bytes);
  if (server->metrics_ != nullptr) {
    std::vector<std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface>> counters;
    counters.push_back(server->service_->metrics().MakeCallCounter());
    builder.experimental().SetInterceptorCreators(std::move(counters));
  }
  // gRPC binds with SO_REUSEPORT by default, so a second server on a port in use would start and
  // take part of its connections; without it the bind fails and Start reports the address in use.
  builder.AddChannelArgument(GRPC_ARG_ALLOW_REUSEPORT, 0);
  server->server_ = builder.BuildAndStart();
  if (server->server_ == nullptr || server->port_ == 0) {
    server->server_.reset();
    return absl::UnavailableError(absl::StrCat("cannot listen on ", options.listen_address,
                                               " (address in use, not local, or not permitted)"));
  }
  std::string host, port;
  SplitHostPort(options.listen_address, &host, &port);
  server->address_ = absl::StrCat(host, ":", server->port_);

  grpc::HealthCheckServiceInterface* health = server->server_->GetHealthCheckService();
  if (health != nullptr) {
    health->SetServingStatus(true);
    health->SetServingStatus(kServiceName, true);
  }
  return server;
}

GeodesicServer::~GeodesicServer() { Shutdown(); }

int GeodesicServer::metrics_port() const { return metrics_ != nullptr ? metrics_->port() : 0; }

void GeodesicServer::Shutdown() {
  std::lock_guard<std::mutex> lock(shutdown_mutex_);
  if (shut_down_ || server_ == nullptr) return;
  shut_down_ = true;
  if (grpc::HealthCheckServiceInterface* health = server_->GetHealthCheckService()) {
    // NOT_SERVING first, so health probes and load balancers see the drain; Shutdown() of the
    // health service also ends its open Watch streams.
    health->SetServingStatus(false);
    health->Shutdown();
  }
  const auto deadline =
      std::chrono::system_clock::now() + absl::ToChronoMilliseconds(options_.drain_timeout);
  server_->Shutdown(deadline);
  // Every call has finished; worker tasks finish their reactor as their last action, so this
  // only waits for their epilogues.
  pool_->WaitIdle();
}

void GeodesicServer::Wait() {
  if (server_ != nullptr) server_->Wait();
}

}  // namespace geodesic::service
