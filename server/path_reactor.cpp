#include "server/path_reactor.h"

#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/geodesic_path.h"
#include "proto/conversions.h"
#include "server/distance_request.h"
#include "server/reactor_support.h"

namespace geodesic::service {
namespace {

class ComputePathReactor final : public StreamingWriteReactor<v1::PathChunk> {
 public:
  ComputePathReactor(ServiceState& state, grpc::CallbackServerContext* context,
                     const v1::PathRequest& request)
      : StreamingWriteReactor(state, context) {
    mesh_id_ = request.request().mesh_id().substr(0, 64);
    num_targets_ = static_cast<std::size_t>(request.request().targets_size());
    if (num_targets_ == 0) {
      FinishWith(absl::InvalidArgumentError("a path request needs targets (one path each)"));
      return;
    }
    absl::StatusOr<ParsedDistanceRequest> parsed = ParseDistanceRequest(state_, request.request());
    if (!parsed.ok()) {
      FinishWith(parsed.status());
      return;
    }
    request_ = *std::move(parsed);
    // The field is needed at every vertex the paths may cross, not at the targets only.
    targets_ = std::move(request_.targets);
    state_.pool->Submit([this] { Run(); });
  }

  void OnDone() override {
    AfterGrpcCallsBack(this);
    RequestLog::Line line = StartCallLine("ComputePath", context_);
    line.Add("mesh", mesh_id_);
    line.Add("targets", num_targets_);
    line.Add("method", MethodName(request_.options.method));
    line.Add("cache_hit", reference_cache_hit_);
    line.Add("compute_ms", compute_ms_);
    line.Add("queue_ms", queue_ms_);
    WriteCallLine(state_.log, line, start_, status_);
    idle_.Stop([this] { delete this; });
  }

 private:
  // On a worker.
  void Run() {
    queue_ms_ = MillisecondsSince(start_);
    if (cancellation_.ShouldStop()) return FinishWith(cancellation_.StopStatus());
    const Clock::time_point compute_start = Clock::now();
    std::shared_ptr<const CachedMesh> mesh;
    absl::StatusOr<DistanceOutcome> outcome = ComputeParsed(state_, request_, cancellation_, &mesh);
    if (!outcome.ok()) return FinishWith(cancellation_.Translate(outcome.status()));
    reference_cache_hit_ = outcome->reference_cache_hit;
    GeodesicPathOptions options;
    options.execution.cancel = cancellation_.AsCallback();
    absl::StatusOr<std::vector<GeodesicPath>> paths =
        TraceGeodesicPaths(*mesh->mesh, request_.sources, outcome->answer, *targets_, options);
    if (!paths.ok()) return FinishWith(cancellation_.Translate(paths.status()));
    paths_ = *std::move(paths);
    compute_ms_ = MillisecondsSince(compute_start);
    WriteNext();
  }

  void WriteNext() override {
    chunk_.Clear();
    if (next_ == 0) {
      v1::PathSummary* summary = chunk_.mutable_summary();
      summary->set_num_paths(static_cast<std::uint32_t>(paths_.size()));
      summary->set_reference_cache_hit(reference_cache_hit_);
      summary->set_compute_ms(compute_ms_);
      summary->set_queue_ms(queue_ms_);
      summary->set_method(ToProto(request_.options.method));
    }
    chunk_.set_target(static_cast<std::uint32_t>(next_));
    *chunk_.mutable_path() = ToProto(paths_[next_]);
    ++next_;
    WriteChunk(next_ == paths_.size());
  }

  const Clock::time_point start_ = Clock::now();
  std::string mesh_id_;
  std::size_t num_targets_ = 0;
  ParsedDistanceRequest request_;
  std::shared_ptr<const std::vector<SurfacePoint>> targets_;
  std::vector<GeodesicPath> paths_;
  std::size_t next_ = 0;
  bool reference_cache_hit_ = false;
  double compute_ms_ = 0;
  double queue_ms_ = 0;
};

}  // namespace

grpc::ServerWriteReactor<v1::PathChunk>* StartComputePath(ServiceState& state,
                                                          grpc::CallbackServerContext* context,
                                                          const v1::PathRequest& request) {
  return new ComputePathReactor(state, context, request);
}

}  // namespace geodesic::service
