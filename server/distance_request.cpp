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
  if (static_cast<std::size_t>(request.targets_size()) > limits.max_targets) {
    return absl::ResourceExhaustedError(absl::StrCat("request has ", request.targets_size(),
                                                     " targets; the server accepts at most ",
                                                     limits.max_targets));
  }
  ASSIGN_OR_RETURN(parsed.sources, SurfacePointsFromProto(request.sources(), "source"));
  if (request.targets_size() > 0) {
    ASSIGN_OR_RETURN(std::vector<SurfacePoint> targets,
                     SurfacePointsFromProto(request.targets(), "target"));
    parsed.targets = std::make_shared<const std::vector<SurfacePoint>>(std::move(targets));
  }
  RETURN_IF_ERROR(ValidateValueEncoding(request.value_encoding()));
  parsed.value_encoding = request.value_encoding();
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

absl::StatusOr<std::vector<ParsedDistanceRequest>> ParseDistanceMatrixRequest(
    ServiceState& state, const v1::DistanceMatrixRequest& request) {
  if (request.request().targets_size() == 0) {
    return absl::InvalidArgumentError("a distance matrix needs targets (its columns)");
  }
  ASSIGN_OR_RETURN(ParsedDistanceRequest all, ParseDistanceRequest(state, request.request()));
  // Each row copies everything but the sources (its own one) and shares the targets.
  const std::vector<SurfacePoint> sources = std::move(all.sources);
  all.sources.clear();
  std::vector<ParsedDistanceRequest> rows(sources.size(), all);
  for (std::size_t i = 0; i < rows.size(); ++i) rows[i].sources = {sources[i]};
  return rows;
}

absl::StatusOr<DistanceOutcome> ComputeParsed(ServiceState& state, ParsedDistanceRequest& request,
                                              const CallCancellation& cancellation,
                                              std::shared_ptr<const CachedMesh>* held_mesh) {
  ASSIGN_OR_RETURN(std::shared_ptr<const CachedMesh> mesh,
                   state.repository.Get(std::move(request.mesh)));
  state.computes.fetch_add(1, std::memory_order_relaxed);
  // A query that is the first to need a hole's crossing table builds it on its own worker's
  // thread plus the workers idle right now, so that first queries arriving together share the
  // cores instead of starting --workers threads each.
  const ExecutionContext execution{cancellation.AsCallback(), 1 + state.pool->idle_threads()};
  ASSIGN_OR_RETURN(DistanceOutcome outcome,
                   state.repository.Compute(*mesh, request.sources, request.options, execution,
                                            request.target_span()));
  state.metrics.ObserveCompute(outcome.compute_ms);
  // The call holds the answer until its client has read it: counted, so that calls nobody
  // reads cannot make the server hold a field each.
  ASSIGN_OR_RETURN(outcome.held, state.results.TryHold(outcome.answer.memory_bytes()));
  if (held_mesh != nullptr) *held_mesh = std::move(mesh);
  return outcome;
}

std::size_t FillDistanceChunk(const DistanceOutcome& outcome, const ParsedDistanceRequest& request,
                              double queue_ms, std::size_t offset, v1::DistanceChunk* chunk) {
  chunk->Clear();
  const std::span<const double> distance = outcome.answer.distance();
  const std::span<const std::uint8_t> shadow =
      request.return_shadow ? outcome.answer.shadow() : std::span<const std::uint8_t>();
  if (offset == 0) {
    v1::DistanceSummary* summary = chunk->mutable_summary();
    summary->set_num_vertices(outcome.num_vertices);
    summary->set_unreached_count(outcome.answer.unreached_count);
    summary->set_shadow_count(outcome.answer.shadow_count);
    summary->set_corrected_count(outcome.answer.corrected_count);
    summary->set_reference_cache_hit(outcome.reference_cache_hit);
    summary->set_compute_ms(outcome.compute_ms);
    summary->set_queue_ms(queue_ms);
    summary->set_method(ToProto(request.options.method));
    summary->set_has_shadow(!shadow.empty());
    summary->set_num_values(distance.size());
    summary->set_value_encoding(request.value_encoding);
  }
  const std::size_t end = std::min(distance.size(), offset + request.values_per_chunk);
  chunk->set_offset(offset);
  // The encoding was validated at parsing.
  SetChunkValues(distance.subspan(offset, end - offset), request.value_encoding, chunk)
      .IgnoreError();
  if (!shadow.empty()) {
    chunk->set_shadow(reinterpret_cast<const char*>(shadow.data() + offset), end - offset);
  }
  return end;
}

}  // namespace geodesic::service
