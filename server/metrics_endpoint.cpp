#include "server/metrics_endpoint.h"

#include <exception>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "prometheus/collectable.h"
#include "prometheus/exposer.h"
#include "prometheus/metric_family.h"
#include "prometheus/registry.h"

namespace geodesic::service {
namespace {

prometheus::MetricFamily Single(const char* name, const char* help, prometheus::MetricType type,
                                double value) {
  prometheus::ClientMetric metric;
  if (type == prometheus::MetricType::Counter) {
    metric.counter.value = value;
  } else {
    metric.gauge.value = value;
  }
  return {name, help, type, {metric}};
}

prometheus::MetricFamily Counter(const char* name, const char* help, double value) {
  return Single(name, help, prometheus::MetricType::Counter, value);
}

prometheus::MetricFamily Gauge(const char* name, const char* help, double value) {
  return Single(name, help, prometheus::MetricType::Gauge, value);
}

// The service's own counters, read at each scrape: they are kept where the work is done (the
// caches, the store, the upload admission) for the tests and ListMeshes already.
class StatsCollectable final : public prometheus::Collectable {
 public:
  explicit StatsCollectable(std::function<ServiceStats()> stats) : stats_(std::move(stats)) {}

  std::vector<prometheus::MetricFamily> Collect() const override {
    const ServiceStats s = stats_();
    return {
        Gauge("geodesic_mesh_cache_bytes", "Bytes of prepared meshes in memory",
              s.mesh_cache_bytes),
        Gauge("geodesic_mesh_cache_budget_bytes", "Mesh cache budget (--cache-bytes)",
              s.mesh_cache_budget_bytes),
        Gauge("geodesic_mesh_cache_meshes", "Meshes in memory", s.meshes),
        Counter("geodesic_mesh_cache_hits_total", "Mesh lookups that found the mesh in memory",
                s.mesh_cache.hits),
        Counter("geodesic_mesh_cache_misses_total",
                "Mesh lookups that did not (evicted, never uploaded or deleted)",
                s.mesh_cache.misses),
        Counter("geodesic_mesh_cache_evictions_total", "Meshes evicted to make room",
                s.mesh_cache.evictions),
        Gauge("geodesic_reference_cache_bytes", "Bytes of cached plain-FMM reference fields",
              s.reference_cache.bytes_used),
        Gauge("geodesic_reference_cache_budget_bytes",
              "Reference-field cache budget (--reference-cache-bytes)",
              s.reference_cache.budget_bytes),
        Gauge("geodesic_reference_cache_entries", "Cached reference fields",
              s.reference_cache.entries),
        Counter("geodesic_reference_cache_hits_total",
                "Queries answered from a cached reference field", s.reference_cache.hits),
        Counter("geodesic_reference_cache_misses_total",
                "Queries that marched their reference field", s.reference_cache.misses),
        Gauge("geodesic_uploads_in_flight", "Uploads being received or prepared now",
              s.active_uploads),
        Counter("geodesic_uploads_total", "Uploads stored", s.uploads),
        Counter("geodesic_computes_total", "Distance computations run (batch items included)",
                s.computes),
        Counter("geodesic_store_reads_total", "Mesh files read from the store (--store)",
                s.store.reads),
        Counter("geodesic_store_read_errors_total",
                "Store reads that failed (missing, damaged, unreadable)", s.store.read_errors),
        Counter("geodesic_store_writes_total", "Durable mesh writes to the store", s.store.writes),
        Counter("geodesic_store_write_errors_total", "Store writes that failed",
                s.store.write_errors),
        Counter("geodesic_store_reloads_total", "Meshes read back from the store after an eviction",
                s.store_reloads),
    };
  }

 private:
  const std::function<ServiceStats()> stats_;
};

}  // namespace

absl::StatusOr<std::unique_ptr<MetricsEndpoint>> MetricsEndpoint::Start(
    const std::string& address, const ServiceMetrics& metrics,
    std::function<ServiceStats()> stats) {
  std::unique_ptr<MetricsEndpoint> endpoint(new MetricsEndpoint());
  try {
    // civetweb, under the Exposer, reports a bind failure by throwing.
    endpoint->exposer_ = std::make_unique<prometheus::Exposer>(address, /*num_threads=*/2);
  } catch (const std::exception&) {
    return absl::UnavailableError(absl::StrCat("cannot serve metrics on ", address,
                                               " (address in use, not local, or not permitted)"));
  }
  const std::vector<int> ports = endpoint->exposer_->GetListeningPorts();
  if (ports.empty()) {
    return absl::UnavailableError(absl::StrCat("cannot serve metrics on ", address));
  }
  endpoint->port_ = ports.front();
  endpoint->stats_ = std::make_shared<StatsCollectable>(std::move(stats));
  endpoint->exposer_->RegisterCollectable(metrics.registry());
  endpoint->exposer_->RegisterCollectable(endpoint->stats_);
  return endpoint;
}

MetricsEndpoint::~MetricsEndpoint() = default;

}  // namespace geodesic::service
