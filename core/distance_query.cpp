#include "core/distance_query.h"

#include <algorithm>
#include <cmath>
#include <utility>
#include <variant>

#include "absl/strings/str_format.h"
#include "core/prepared_mesh.h"
#include "core/status_macros.h"

namespace geodesic {

absl::Status DistanceOptions::Validate() const {
  RETURN_IF_ERROR(ValidateLambda(lambda));
  if (std::isnan(max_distance) || max_distance <= 0) {
    // Named as the request field is, since this is what a service client sees.
    return absl::InvalidArgumentError(
        absl::StrFormat("max_distance must be positive, got %g", max_distance));
  }
  return absl::OkStatus();
}

absl::Status CheckSourcesCanPropagate(const TriangleMesh& mesh,
                                      std::span<const SurfacePoint> sources) {
  for (const SurfacePoint& source : sources) {
    const VertexId* vertex = std::get_if<VertexId>(&source.location);
    // A face point, an out-of-range vertex (the solvers reject it with their own message) or a
    // vertex with faces: something can propagate, or the error is someone else's.
    if (vertex == nullptr || *vertex >= mesh.num_vertices() ||
        !mesh.vertex_corners(*vertex).empty()) {
      return absl::OkStatus();
    }
  }
  if (sources.empty()) return absl::OkStatus();
  const VertexId first = std::get<VertexId>(sources.front().location);
  return absl::FailedPreconditionError(absl::StrFormat(
      "every source is an isolated vertex of this mesh (e.g. vertex %d, which no face uses): "
      "no distance can propagate from them",
      first));
}

double ValueAt(const TriangleMesh& mesh, std::span<const double> field, const SurfacePoint& point) {
  if (const VertexId* v = std::get_if<VertexId>(&point.location)) return field[*v];
  const FacePoint& p = std::get<FacePoint>(point.location);
  const Triangle& corners = mesh.triangle(p.face);
  double value = 0;
  for (int k = 0; k < 3; ++k) {
    // A corner of zero weight does not bound the point (it may be unreached: +inf * 0 is NaN).
    if (p.barycentric[k] != 0) value += p.barycentric[k] * field[corners[k]];
  }
  return value;
}

absl::Status ValidateTargets(const TriangleMesh& mesh, std::span<const SurfacePoint> targets) {
  for (std::size_t i = 0; i < targets.size(); ++i) {
    if (absl::Status s = ValidateSurfacePoint(mesh, targets[i]); !s.ok()) {
      return absl::InvalidArgumentError(absl::StrFormat("target %d: %s", i, s.message()));
    }
  }
  return absl::OkStatus();
}

std::vector<VertexId> TargetStopVertices(const PreparedMesh& mesh, DistanceMethod method,
                                         std::span<const SurfacePoint> targets) {
  std::vector<VertexId> stop;
  if (method == DistanceMethod::kOpenBoundary && mesh.mesh().has_boundary()) return stop;
  for (const SurfacePoint& target : targets) {
    if (const VertexId* v = std::get_if<VertexId>(&target.location)) {
      stop.push_back(*v);
      continue;
    }
    const FacePoint& p = std::get<FacePoint>(target.location);
    for (int k = 0; k < 3; ++k) {
      if (p.barycentric[k] != 0) stop.push_back(mesh.mesh().triangle(p.face)[k]);
    }
  }
  return stop;
}

absl::StatusOr<DistanceField> ComputeReferenceField(const PreparedMesh& mesh,
                                                    std::span<const SurfacePoint> sources,
                                                    double max_distance,
                                                    const ExecutionContext& execution,
                                                    std::span<const VertexId> stop_when_accepted) {
  FastMarchingOptions options;
  options.max_distance = max_distance;
  options.execution = execution;
  options.stop_when_accepted = stop_when_accepted;
  return mesh.fast_marching().Compute(sources, options);
}

std::span<const double> DistanceAnswer::distance() const {
  if (at_targets_) return target_distance_;
  if (uses_reference_values) return reference->distance;
  return open_boundary.distance;
}

std::span<const std::uint8_t> DistanceAnswer::shadow() const {
  if (at_targets_) return target_shadow_;
  if (!uses_reference_values) return open_boundary.shadow;
  if (!reference->boundary_shadow.empty()) return reference->boundary_shadow;
  return zero_shadow_;
}

std::size_t DistanceAnswer::memory_bytes() const {
  std::size_t bytes = sizeof(DistanceAnswer) + (reference ? reference->memory_bytes() : 0) +
                      open_boundary.distance.capacity() * sizeof(double) +
                      open_boundary.shadow.capacity() + zero_shadow_.capacity() +
                      target_distance_.capacity() * sizeof(double) + target_shadow_.capacity();
  for (const std::string& reason : open_boundary.holes_left_open) bytes += reason.capacity();
  return bytes;
}

namespace {

OpenBoundaryOptions OpenBoundaryOptionsFor(const DistanceOptions& options,
                                           const ExecutionContext& execution) {
  OpenBoundaryOptions open_options;
  open_options.lambda = options.lambda;
  open_options.max_distance = options.max_distance;
  open_options.execution = execution;
  return open_options;
}

// An open-boundary answer around its field.
DistanceAnswer OpenBoundaryAnswer(std::shared_ptr<const DistanceField> reference,
                                  OpenBoundaryField field) {
  DistanceAnswer answer;
  answer.reference = std::move(reference);
  answer.open_boundary = std::move(field);
  answer.unreached_count = answer.open_boundary.unreached_count;
  answer.shadow_count = answer.open_boundary.shadow_count;
  answer.corrected_count = answer.open_boundary.corrected_count;
  return answer;
}

}  // namespace

absl::StatusOr<DistanceAnswer> AnswerFromReference(const PreparedMesh& mesh,
                                                   std::span<const SurfacePoint> sources,
                                                   const DistanceOptions& options,
                                                   std::shared_ptr<const DistanceField> reference,
                                                   const ExecutionContext& execution) {
  if (options.method == DistanceMethod::kFastMarching) {
    DistanceAnswer answer;
    answer.reference = std::move(reference);
    answer.uses_reference_values = true;
    answer.unreached_count = answer.reference->unreached_count;
    const std::vector<std::uint8_t>& boundary_shadow = answer.reference->boundary_shadow;
    answer.shadow_count = static_cast<std::size_t>(
        std::count(boundary_shadow.begin(), boundary_shadow.end(), std::uint8_t{1}));
    if (boundary_shadow.empty()) answer.zero_shadow_.assign(answer.reference->distance.size(), 0);
    return answer;
  }
  ASSIGN_OR_RETURN(OpenBoundaryField field,
                   mesh.open_boundary().Compute(sources, *reference,
                                                OpenBoundaryOptionsFor(options, execution)));
  return OpenBoundaryAnswer(std::move(reference), std::move(field));
}

absl::StatusOr<DistanceAnswer> AnswerWithNewReference(
    const PreparedMesh& mesh, std::span<const SurfacePoint> sources, const DistanceOptions& options,
    const ExecutionContext& execution, std::span<const VertexId> stop_when_accepted,
    std::shared_ptr<const DistanceField>* reference) {
  if (options.method != DistanceMethod::kOpenBoundary || !stop_when_accepted.empty()) {
    ASSIGN_OR_RETURN(DistanceField field, ComputeReferenceField(mesh, sources, options.max_distance,
                                                                execution, stop_when_accepted));
    *reference = std::make_shared<const DistanceField>(std::move(field));
    return AnswerFromReference(mesh, sources, options, *reference, execution);
  }
  ASSIGN_OR_RETURN(ReferenceAndField both,
                   mesh.open_boundary().ComputeWithReference(
                       sources, OpenBoundaryOptionsFor(options, execution)));
  *reference = std::make_shared<const DistanceField>(std::move(both.reference));
  return OpenBoundaryAnswer(*reference, std::move(both.field));
}

absl::Status RestrictToTargets(const TriangleMesh& mesh, std::span<const SurfacePoint> targets,
                               DistanceAnswer& answer) {
  if (answer.at_targets_) return absl::InvalidArgumentError("answer is restricted already");
  RETURN_IF_ERROR(ValidateTargets(mesh, targets));
  const std::span<const double> distance = answer.distance();
  const std::span<const std::uint8_t> shadow = answer.shadow();
  const std::span<const double> reference = answer.reference->distance;
  std::vector<double> values(targets.size());
  std::vector<std::uint8_t> bits(targets.size(), 0);
  answer.unreached_count = answer.shadow_count = answer.corrected_count = 0;
  for (std::size_t i = 0; i < targets.size(); ++i) {
    const SurfacePoint& target = targets[i];
    values[i] = ValueAt(mesh, distance, target);
    if (const VertexId* v = std::get_if<VertexId>(&target.location)) {
      bits[i] = shadow[*v];
    } else {
      const FacePoint& p = std::get<FacePoint>(target.location);
      for (int k = 0; k < 3; ++k) {
        if (p.barycentric[k] != 0) bits[i] |= shadow[mesh.triangle(p.face)[k]];
      }
    }
    answer.unreached_count += std::isinf(values[i]);
    answer.shadow_count += bits[i];
    answer.corrected_count += values[i] < ValueAt(mesh, reference, target);
  }
  answer.target_distance_ = std::move(values);
  answer.target_shadow_ = std::move(bits);
  answer.at_targets_ = true;
  // The per-vertex fields are not needed any more (a matrix holds many answers at once).
  answer.reference.reset();
  answer.open_boundary = OpenBoundaryField();
  answer.zero_shadow_.clear();
  answer.uses_reference_values = false;
  return absl::OkStatus();
}

absl::StatusOr<DistanceAnswer> AnswerDistanceQuery(const PreparedMesh& mesh,
                                                   std::span<const SurfacePoint> sources,
                                                   const DistanceOptions& options,
                                                   const ExecutionContext& execution,
                                                   std::span<const SurfacePoint> targets) {
  RETURN_IF_ERROR(options.Validate());
  RETURN_IF_ERROR(ValidateTargets(mesh.mesh(), targets));
  const std::vector<VertexId> stop = TargetStopVertices(mesh, options.method, targets);
  std::shared_ptr<const DistanceField> reference;
  ASSIGN_OR_RETURN(DistanceAnswer answer,
                   AnswerWithNewReference(mesh, sources, options, execution, stop, &reference));
  if (!targets.empty()) RETURN_IF_ERROR(RestrictToTargets(mesh.mesh(), targets, answer));
  return answer;
}

}  // namespace geodesic
