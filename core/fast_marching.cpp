#include "core/fast_marching.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "absl/strings/str_format.h"
#include "core/marching_front.h"
#include "core/status_macros.h"

namespace geodesic {

namespace {
// Up to this many sources the field is clamped to the straight-line distance (a few distance
// evaluations per vertex); with more, the clamp would cost more than the march.
constexpr std::size_t kMaxSourcesForChordClamp = 8;
// d^2 > c2 (1 + this) implies d > sqrt(c2) whatever the round-off of the squares and the root
// (a few ulps, far below this).
constexpr double kChordTestSlack = 1e-12;
}  // namespace

absl::Status ValidateSources(const TriangleMesh& mesh, std::span<const SurfacePoint> sources) {
  if (sources.empty()) return absl::InvalidArgumentError("no sources given");
  for (std::size_t i = 0; i < sources.size(); ++i) {
    if (absl::Status s = ValidateSurfacePoint(mesh, sources[i]); !s.ok()) {
      return absl::InvalidArgumentError(absl::StrFormat("source %d: %s", i, s.message()));
    }
  }
  return absl::OkStatus();
}

absl::Status ValidateMaxDistance(double max_distance) {
  if (!(max_distance > 0)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("max distance must be positive, got %g", max_distance));
  }
  return absl::OkStatus();
}

FastMarchingSolver::FastMarchingSolver(const TriangleMesh& mesh) : mesh_(mesh), stencils_(mesh) {}

FastMarchingSolver::FastMarchingSolver(const TriangleMesh& mesh, MarchingStencils stencils)
    : mesh_(mesh), stencils_(std::move(stencils)) {}

absl::StatusOr<DistanceField> FastMarchingSolver::Compute(
    std::span<const SurfacePoint> sources, const FastMarchingOptions& options) const {
  if (absl::Status s = ValidateSources(mesh_, sources); !s.ok()) return s;
  if (absl::Status s = ValidateMaxDistance(options.max_distance); !s.ok()) return s;
  // The vertices still to accept before the march may stop early (none: it never does).
  std::vector<std::uint8_t> awaited;
  std::size_t awaited_count = 0;
  if (!options.stop_when_accepted.empty()) {
    awaited.assign(mesh_.num_vertices(), 0);
    for (VertexId v : options.stop_when_accepted) {
      if (v >= mesh_.num_vertices()) {
        return absl::InvalidArgumentError(absl::StrFormat(
            "stop vertex %d is not a vertex of the mesh (%d vertices)", v, mesh_.num_vertices()));
      }
      awaited_count += awaited[v] == 0;
      awaited[v] = 1;
    }
  }

  if (!options.confine_to.empty() && options.confine_to.size() != mesh_.num_vertices()) {
    return absl::InvalidArgumentError(
        absl::StrFormat("confine_to has %d entries for a mesh of %d vertices",
                        options.confine_to.size(), mesh_.num_vertices()));
  }

  const bool track_shadow = mesh_.has_boundary();
  MarchingFront front(mesh_, stencils_, options.update_rule, options.unfold_obtuse_corners);
  if (!options.confine_to.empty()) front.RestrictTargets(options.confine_to);
  std::vector<std::uint8_t> shadow(track_shadow ? mesh_.num_vertices() : 0, 0);
  front.SeedSources(sources);

  // A new value's shadow bit: set when the wave restarted at a boundary vertex (other than a
  // source), inherited from the vertices the value was computed from otherwise.
  auto on_improve = [&](VertexId target, const Candidate& candidate) {
    if (!track_shadow) return;
    std::uint8_t bit = 0;
    for (int i = 0; i < candidate.num_parents; ++i) bit |= shadow[candidate.parents[i]];
    // A source on the boundary is where the wave starts, not a restart around a hole.
    if (candidate.pivot != kInvalidIndex && mesh_.is_boundary_vertex(candidate.pivot) &&
        !front.is_frozen(candidate.pivot)) {
      bit = 1;
    }
    shadow[target] = bit;
  };

  // No surface path is shorter than the straight segment. Near slivers the unfolded stencils can
  // undershoot it by a fraction of a percent; clamping at acceptance keeps every value (and what
  // is propagated from it) at or above the chord to the nearest source.
  std::vector<Vec3> source_positions;
  if (sources.size() <= kMaxSourcesForChordClamp) {
    for (const SurfacePoint& s : sources) source_positions.push_back(PositionOf(mesh_, s));
  }

  std::size_t accepted = 0;
  while (true) {
    const VertexId v = front.PopNext();
    if (v == kInvalidIndex) break;
    if (front.distance(v) > options.max_distance) break;
    if (!source_positions.empty()) {
      // Compared squared first: only a value within round-off of the chord, or below it, needs
      // the square roots, which then decide exactly as before.
      const double d = front.distance(v);
      const Vec3& x = mesh_.position(v);
      double chord_squared = kInfinity;
      for (const Vec3& s : source_positions) {
        const Vec3 e = s - x;
        chord_squared = std::min(chord_squared, e.x * e.x + e.y * e.y + e.z * e.z);
      }
      if (!(d * d > chord_squared * (1 + kChordTestSlack))) {
        double chord = kInfinity;
        for (const Vec3& s : source_positions) chord = std::min(chord, Distance(s, x));
        if (d < chord) front.SetAccepted(v, chord);
      }
    }
    front.Accept(v);
    if (awaited_count > 0 && awaited[v] && --awaited_count == 0) break;
    if ((++accepted & (kCancelPollInterval - 1)) == 0) {
      RETURN_IF_ERROR(options.execution.CheckNotCancelled("distance computation"));
    }
    front.RelaxNeighbours(v, [&](VertexId target, const Candidate& candidate) {
      if (front.Offer(target, candidate.value)) on_improve(target, candidate);
    });
  }

  DistanceField field;
  field.distance = front.AcceptedDistances();
  for (double d : field.distance) field.unreached_count += std::isinf(d) ? 1 : 0;
  if (track_shadow) {
    for (std::size_t v = 0; v < shadow.size(); ++v) {
      if (std::isinf(field.distance[v])) shadow[v] = 0;
    }
    field.boundary_shadow = std::move(shadow);
  }
  return field;
}

absl::StatusOr<DistanceField> ComputeFastMarching(const TriangleMesh& mesh,
                                                  std::span<const SurfacePoint> sources,
                                                  const FastMarchingOptions& options) {
  return FastMarchingSolver(mesh).Compute(sources, options);
}

}  // namespace geodesic
