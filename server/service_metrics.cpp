#include "server/service_metrics.h"

#include <string>

#include "absl/status/status.h"
#include "grpcpp/support/interceptor.h"
#include "prometheus/counter.h"
#include "prometheus/family.h"
#include "prometheus/histogram.h"
#include "prometheus/registry.h"

namespace geodesic::service {
namespace {

// From half a millisecond (a cached reference answered at once) to a minute (an open-boundary
// march over a multi-million-vertex scan); the queue shares them, since a queue wait is one or
// more computations ahead of it.
const prometheus::Histogram::BucketBoundaries& LatencyBuckets() {
  static const prometheus::Histogram::BucketBoundaries* const buckets =
      new prometheus::Histogram::BucketBoundaries{
          0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1, 2.5, 5, 10, 30, 60};
  return *buckets;
}

// The code's upper-case name (OK, NOT_FOUND, ...), as the request log's status= gives it: gRPC's
// codes and absl's are the same numbers.
std::string CodeName(grpc::StatusCode code) {
  return absl::StatusCodeToString(static_cast<absl::StatusCode>(code));
}

// Sees the status a call finishes with (PRE_SEND_STATUS) and counts it; everything else passes.
class CallCounter final : public grpc::experimental::Interceptor {
 public:
  CallCounter(ServiceMetrics* metrics, std::string method)
      : metrics_(metrics), method_(std::move(method)) {}

  void Intercept(grpc::experimental::InterceptorBatchMethods* methods) override {
    if (methods->QueryInterceptionHookPoint(
            grpc::experimental::InterceptionHookPoints::PRE_SEND_STATUS)) {
      metrics_->RecordCall(method_, methods->GetSendStatus().error_code());
    }
    methods->Proceed();
  }

 private:
  ServiceMetrics* const metrics_;
  const std::string method_;
};

class CallCounterFactory final : public grpc::experimental::ServerInterceptorFactoryInterface {
 public:
  explicit CallCounterFactory(ServiceMetrics* metrics) : metrics_(metrics) {}

  grpc::experimental::Interceptor* CreateServerInterceptor(
      grpc::experimental::ServerRpcInfo* info) override {
    return new CallCounter(metrics_, info->method() != nullptr ? info->method() : "");
  }

 private:
  ServiceMetrics* const metrics_;
};

}  // namespace

ServiceMetrics::ServiceMetrics() : registry_(std::make_shared<prometheus::Registry>()) {
  calls_ = &prometheus::BuildCounter()
                .Name("geodesic_rpc_calls_total")
                .Help("Finished calls by gRPC service, method and status code")
                .Register(*registry_);
  errors_ = &prometheus::BuildCounter()
                 .Name("geodesic_rpc_errors_total")
                 .Help("Finished calls whose status code is not OK, by service, method and code")
                 .Register(*registry_);
  queue_seconds_ = &prometheus::BuildHistogram()
                        .Name("geodesic_queue_seconds")
                        .Help("Time a distance computation waited for a worker")
                        .Register(*registry_)
                        .Add({}, LatencyBuckets());
  compute_seconds_ = &prometheus::BuildHistogram()
                          .Name("geodesic_compute_seconds")
                          .Help(
                              "Time a distance computation took on its worker (reference "
                              "field and answer)")
                          .Register(*registry_)
                          .Add({}, LatencyBuckets());
}

void ServiceMetrics::RecordCall(std::string_view method, grpc::StatusCode code) {
  // "/geodesic.v1.GeodesicService/ComputeDistance" -> service and method labels.
  std::string_view service;
  std::string_view rpc = method;
  if (const std::size_t slash = method.rfind('/'); slash != std::string_view::npos) {
    service = method.substr(0, slash);
    if (!service.empty() && service.front() == '/') service.remove_prefix(1);
    rpc = method.substr(slash + 1);
  }
  const prometheus::Labels labels{
      {"service", std::string(service)}, {"rpc", std::string(rpc)}, {"code", CodeName(code)}};
  calls_->Add(labels).Increment();
  if (code != grpc::StatusCode::OK) errors_->Add(labels).Increment();
}

void ServiceMetrics::ObserveQueue(double milliseconds) {
  queue_seconds_->Observe(milliseconds / 1000.0);
}

void ServiceMetrics::ObserveCompute(double milliseconds) {
  compute_seconds_->Observe(milliseconds / 1000.0);
}

std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface>
ServiceMetrics::MakeCallCounter() {
  return std::make_unique<CallCounterFactory>(this);
}

}  // namespace geodesic::service
