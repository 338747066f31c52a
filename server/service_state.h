// What every reactor of the service shares: its configuration, the worker pool, the request
// log, the mesh repository, the budget of results held for streams, the service's counters
// and its metrics.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>

#include "server/mesh_repository.h"
#include "server/request_log.h"
#include "server/result_budget.h"
#include "server/service_config.h"
#include "server/service_metrics.h"
#include "server/worker_pool.h"

namespace geodesic::service {

struct ServiceState {
  ServiceState(const ServiceConfig& service_config, WorkerPool* worker_pool,
               RequestLog* request_log, MeshStore* store)
      : config(service_config),
        pool(worker_pool),
        log(request_log),
        repository(service_config.cache_bytes, service_config.reference_cache_bytes, store),
        results(service_config.result_bytes) {}

  const ServiceConfig config;
  WorkerPool* const pool;
  RequestLog* const log;
  MeshRepository repository;
  ResultBudget results;  // what calls still streaming hold of computed results
  std::atomic<std::uint64_t> uploads{0};
  std::atomic<std::size_t> active_uploads{0};  // being received or prepared now
  std::atomic<std::uint64_t> computes{0};      // distance computations (batch items included)
  ServiceMetrics metrics;  // served when the server has a metrics endpoint (--metrics-listen)
};

}  // namespace geodesic::service
