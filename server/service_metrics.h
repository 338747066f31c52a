// What the server measures for its Prometheus endpoint (--metrics-listen,
// server/metrics_endpoint.h) as events happen: every call's status code per RPC, taken by a gRPC
// server interceptor (so each RPC is counted, health and reflection included, without a line in its
// handler), and the queue and compute times of distance computations. What can be read at any
// moment instead (cache sizes, hits, evictions, store reads and writes, uploads in flight) is
// sampled at each scrape from ServiceStats, so those counters live where the work happens and cost
// nothing more.
#pragma once

#include <memory>
#include <string_view>

#include "grpcpp/support/server_interceptor.h"
#include "grpcpp/support/status.h"

namespace prometheus {
class Counter;
class Histogram;
class Registry;
template <typename T>
class Family;
}  // namespace prometheus

namespace geodesic::service {

class ServiceMetrics {
 public:
  ServiceMetrics();
  ServiceMetrics(const ServiceMetrics&) = delete;
  ServiceMetrics& operator=(const ServiceMetrics&) = delete;

  // One finished call of `method` ("/package.Service/Method", as gRPC names it) with `code`:
  // geodesic_rpc_calls_total, and geodesic_rpc_errors_total when the code is not OK.
  void RecordCall(std::string_view method, grpc::StatusCode code);
  // A distance computation's wait for a worker and its march (milliseconds, as the request log
  // and the result summary give them; the histograms are in seconds, Prometheus' base unit).
  void ObserveQueue(double milliseconds);
  void ObserveCompute(double milliseconds);

  // For the server builder: an interceptor on every call that reports its status to RecordCall.
  // The metrics must outlive the server built with it.
  std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface> MakeCallCounter();

  // What the endpoint exposes of these metrics.
  std::shared_ptr<prometheus::Registry> registry() const { return registry_; }

 private:
  std::shared_ptr<prometheus::Registry> registry_;
  prometheus::Family<prometheus::Counter>* calls_;
  prometheus::Family<prometheus::Counter>* errors_;
  prometheus::Histogram* queue_seconds_;
  prometheus::Histogram* compute_seconds_;
};

}  // namespace geodesic::service
