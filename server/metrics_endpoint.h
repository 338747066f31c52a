// The Prometheus text endpoint (geodesic-server --metrics-listen HOST:PORT): GET /metrics on
// its own small HTTP listener (prometheus-cpp's Exposer), separate from the gRPC port so that
// it can stay inside a cluster while gRPC is exposed, and needs neither TLS nor the token.
// It serves the event metrics of ServiceMetrics and, sampled at each scrape, the service's
// counters (ServiceStats): cache bytes, hits, misses and evictions, reference-cache hits,
// uploads in flight, store reads and writes. docs/service.md lists every series.
#pragma once

#include <functional>
#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "server/geodesic_service.h"
#include "server/service_metrics.h"

namespace prometheus {
class Collectable;
class Exposer;
}  // namespace prometheus

namespace geodesic::service {

class MetricsEndpoint {
 public:
  // Listens on `address` (HOST:PORT; port 0 picks a free port, see port()). `stats` is called
  // on the endpoint's threads at each scrape; it and `metrics` must outlive the endpoint.
  // Unavailable when the address cannot be bound.
  static absl::StatusOr<std::unique_ptr<MetricsEndpoint>> Start(
      const std::string& address, const ServiceMetrics& metrics,
      std::function<ServiceStats()> stats);
  // Stops listening; a scrape in progress finishes first.
  ~MetricsEndpoint();

  int port() const { return port_; }

 private:
  MetricsEndpoint() = default;

  std::shared_ptr<prometheus::Collectable> stats_;
  std::unique_ptr<prometheus::Exposer> exposer_;
  int port_ = 0;
};

}  // namespace geodesic::service
