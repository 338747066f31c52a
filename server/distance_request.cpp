#include "server/distance_request.h"

#include <algorithm>
#include <cstring>
#include <span>
#include <utility>

#include "absl/strings/str_cat.h"
#include "core/status_macros.h"
#include "proto/conversions.h"

namespace geodesic::service {

absl::StatusOr<ParsedDistanceRequest> ParseDistanceRequest(ServiceState& state,
                                                           const v1::DistanceRequest& request) {
  const ServiceLimits& limits = state.config.limits;
  ParsedDistanceRequest parsed;
  if (static_cast<std::size_t>(request.sources_size()) > limits.max_sources) {
    return absl::ResourceExhaustedError(absl::StrCat("request has ", request.sources_size(),
                                                     " sources; the server accepts at most ",
                                                     limits.max_sources, " (--max-sources)"));
  }
  ASSIGN_OR_RETURN(parsed.sources, SourcesFromProto(request.sources()));
  ASSIGN_OR_RETURN(parsed.options.method, FromProto(request.method()));
  if (request.has_lambda()) parsed.options.lambda = request.lambda();
  if (request.has_max_distance()) parsed.options.max_distance = request.max_distance();
  parsed.return_shadow = request.return_shadow();
  RETURN_IF_ERROR(parsed.options.Validate());
  if (parsed.sources.empty()) return absl::InvalidArgumentError("no sources given");

  parsed.values_per_chunk = request.values_per_chunk() == 0 ? limits.default_values_per_chunk
                                                            : request.values_per_chunk();
  if (parsed.values_per_chunk > limits.max_values_per_chunk) {
    return absl::InvalidArgumentError(absl::StrCat("values_per_chunk ", parsed.values_per_chunk,
                                                   " exceeds the limit of ",
                                                   limits.max_values_per_chunk));
  }
  ASSIGN_OR_RETURN(parsed.mesh, state.repository.Locate(request.mesh_id()));
  return parsed;
}

absl::StatusOr<DistanceOutcome> ComputeParsed(ServiceState& state, ParsedDistanceRequest& request,
                                              const CallCancellation& cancellation) {
  ASSIGN_OR_RETURN(std::shared_ptr<const CachedMesh> mesh,
                   state.repository.Get(std::move(request.mesh)));
  state.computes.fetch_add(1, std::memory_order_relaxed);
  // A query that is the first to need a hole's crossing table builds it on its own worker's
  // thread plus the workers idle right now, so that first queries arriving together share the
  // cores instead of starting --workers threads each.
  const ExecutionContext execution{cancellation.AsCallback(), 1 + state.pool->idle_threads()};
  return state.repository.Compute(*mesh, request.sources, request.options, execution);
}

std::size_t FillDistanceChunk(const DistanceOutcome& outcome, const ParsedDistanceRequest& request,
                              double queue_ms, std::size_t offset, v1::DistanceChunk* chunk) {
  chunk->Clear();
  const std::span<const double> distance = outcome.answer.distance();
  const std::span<const std::uint8_t> shadow =
      request.return_shadow ? outcome.answer.shadow() : std::span<const std::uint8_t>();
  if (offset == 0) {
    v1::DistanceSummary* summary = chunk->mutable_summary();
    summary->set_num_vertices(distance.size());
    summary->set_unreached_count(outcome.answer.unreached_count);
    summary->set_shadow_count(outcome.answer.shadow_count);
    summary->set_corrected_count(outcome.answer.corrected_count);
    summary->set_reference_cache_hit(outcome.reference_cache_hit);
    summary->set_compute_ms(outcome.compute_ms);
    summary->set_queue_ms(queue_ms);
    summary->set_method(ToProto(request.options.method));
    summary->set_has_shadow(!shadow.empty());
  }
  const std::size_t end = std::min(distance.size(), offset + request.values_per_chunk);
  chunk->set_offset(offset);
  google::protobuf::RepeatedField<double>* values = chunk->mutable_values();
  values->Resize(static_cast<int>(end - offset), 0.0);
  std::memcpy(values->mutable_data(), distance.data() + offset, (end - offset) * sizeof(double));
  if (!shadow.empty()) {
    chunk->set_shadow(reinterpret_cast<const char*>(shadow.data() + offset), end - offset);
  }
  return end;
}

}  // namespace geodesic::service
