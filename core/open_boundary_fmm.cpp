#include "core/open_boundary_fmm.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <utility>

#include "absl/strings/str_format.h"
#include "core/marching_front.h"
#include "core/parallel_for.h"
#include "core/status_macros.h"

namespace geodesic {
namespace {

// Above this many sources the chord guard (straight-line distance to the nearest source) costs
// more than the march itself; the remaining guard (never above the reference) still holds.
constexpr std::size_t kMaxSourcesForChordGuard = 1024;
// Label correction may revisit a vertex; this bounds the total work to a multiple of the
// shadow's size whatever the priority blend does.
constexpr std::size_t kMaxPopsPerShadowVertex = 16;

// Straight-line distance to the nearest source at every vertex of `mesh` where `mask` is set
// (0 elsewhere): no surface path is shorter. All zeros above kMaxSourcesForChordGuard sources.
template <typename Surface>
std::vector<double> ChordToNearestSource(const Surface& mesh, std::span<const SurfacePoint> sources,
                                         const std::vector<std::uint8_t>& mask) {
  std::vector<double> chord(mesh.num_vertices(), 0.0);
  if (sources.size() > kMaxSourcesForChordGuard) return chord;
  std::vector<Vec3> source_positions;
  for (const SurfacePoint& s : sources) source_positions.push_back(PositionOf(mesh, s));
  for (VertexId v = 0; v < mesh.num_vertices(); ++v) {
    if (!mask[v]) continue;
    double best = kInfinity;
    for (const Vec3& s : source_positions) best = std::min(best, Distance(s, mesh.position(v)));
    chord[v] = best;
  }
  return chord;
}

// Whether any vertex of a rim is in the shadow.
bool AnyInShadow(const std::vector<VertexId>& rim, const std::vector<std::uint8_t>& shadow) {
  return std::any_of(rim.begin(), rim.end(), [&](VertexId v) { return shadow[v] != 0; });
}

// Pops the front until it is empty, accepting each vertex and handing it to `relax`; polls the
// cancel callback every kCancelPollInterval pops and stops after `max_pops` (label correction
// that does not settle keeps what is known).
template <typename Front, typename Relax>
absl::Status MarchWithLabelCorrection(Front& front, std::size_t max_pops,
                                      const ExecutionContext& execution, Relax&& relax) {
  std::size_t pops = 0;
  while (true) {
    const VertexId v = front.PopNext();
    if (v == kInvalidIndex) return absl::OkStatus();
    front.Accept(v);
    if ((++pops & (kCancelPollInterval - 1)) == 0) {
      RETURN_IF_ERROR(execution.CheckNotCancelled("distance computation"));
    }
    if (pops > max_pops) return absl::OkStatus();
    relax(v);
  }
}

}  // namespace

absl::Status ValidateLambda(double lambda) {
  if (!(lambda >= 0 && lambda <= 1)) {
    return absl::InvalidArgumentError(absl::StrFormat("lambda must lie in [0, 1], got %g", lambda));
  }
  return absl::OkStatus();
}

OpenBoundarySolver::OpenBoundarySolver(const FastMarchingSolver& fmm, const MeshAnalysis& analysis,
                                       FilledDomainOptions domain_options)
    : fmm_(fmm), analysis_(analysis), domain_options_(std::move(domain_options)) {
  // The models' crossing tables are built by the first query that crosses each hole: a mesh
  // queried with plain FMM only, or whose holes no shadow reaches, never pays for them.
  for (const BoundaryLoop& loop : analysis.boundary_loops) holes_.emplace_back(fmm.mesh(), loop);
}

OpenBoundarySolver::Crossing OpenBoundarySolver::CrossingOf(const HoleModel& hole,
                                                            const OpenBoundaryOptions& options) {
  if (options.patch_model == PatchModel::kNone || !hole.usable()) return Crossing::kNever;
  const double curvature = hole.total_curvature();
  if (std::abs(curvature) <= options.max_patch_curvature) return Crossing::kAlways;
  // Beyond the gate only saddles: over a tip or a bump the hidden surface bulges out, and the
  // fill undershoots it even where its calibration found the surroundings well matched.
  return curvature < 0 && options.patch_model == PatchModel::kFairedFill &&
                 options.cross_calibrated_saddles
             ? Crossing::kIfCalibrated
             : Crossing::kNever;
}

absl::StatusOr<const FilledDomain*> OpenBoundarySolver::BuildDomain(
    const ExecutionContext& execution) const {
  return domain_.GetOrBuild(execution, [&] {
    FilledDomainOptions domain_options = domain_options_;
    domain_options.execution = execution;
    return FilledDomain::Build(fmm_, analysis_, domain_options);
  });
}

bool OpenBoundarySolver::CrossesFilledHole(const DomainHole& hole,
                                           const OpenBoundaryOptions& options) {
  return hole.filled && !(std::abs(hole.total_curvature) > options.max_filled_curvature) &&
         !(hole.rim_crease > options.max_fill_crease);
}

absl::Status OpenBoundarySolver::BuildHoleTables(const OpenBoundaryOptions& options) const {
  if (options.patch_model == PatchModel::kMarchedFill) {
    if (analysis_.boundary_loops.empty()) return absl::OkStatus();
    return BuildDomain(options.execution).status();
  }
  std::vector<std::size_t> loops;
  for (std::size_t loop = 0; loop < holes_.size(); ++loop) {
    if (CrossingOf(holes_[loop], options) != Crossing::kNever) loops.push_back(loop);
  }
  return BuildTables(loops, options);
}

absl::Status OpenBoundarySolver::BuildTables(const std::vector<std::size_t>& loops,
                                             const OpenBoundaryOptions& options) const {
  std::vector<std::size_t> missing;
  for (std::size_t loop : loops) {
    if (!holes_[loop].HasTable(options.patch_model)) missing.push_back(loop);
  }
  // One table per thread while there are more tables than threads; the threads left over share
  // each table's marches.
  return ParallelForSharing(missing.size(), options.execution,
                            [&](std::size_t i, const ExecutionContext& execution) {
                              return holes_[missing[i]].BuildTable(options.patch_model, execution);
                            });
}

std::size_t OpenBoundarySolver::memory_bytes() const {
  std::size_t bytes = sizeof(*this);
  for (const HoleModel& h : holes_) bytes += h.memory_bytes();
  if (const FilledDomain* domain = filled_domain()) return bytes + domain->memory_bytes();
  if (analysis_.boundary_loops.empty()) return bytes;
  // Not built yet: counted at the size it will have, so that a cache charging a mesh when it
  // is stored is not overrun when its first open-boundary query builds it. The domain holds the
  // fills (about n^2 / 4 pi vertices for a rim of n at the rim's spacing, the square of the
  // spacing scale's inverse times that at another, graded beyond the vertex budget to at most
  // about twice the rim), each vertex costing about what one of the mesh costs with its
  // stencils, and a flag per mesh vertex. (A scale that is not positive fails the build; the
  // estimate then counts the default's.)
  const double scale =
      domain_options_.fill_shape.spacing_scale > 0 ? domain_options_.fill_shape.spacing_scale : 1;
  double fill_vertices = 0;
  for (const BoundaryLoop& loop : analysis_.boundary_loops) {
    const double n = static_cast<double>(loop.vertices.size());
    fill_vertices += std::min(n * n / (4 * std::numbers::pi * scale * scale),
                              static_cast<double>(domain_options_.max_fill_vertices) + 2 * n);
  }
  const double share = fill_vertices / static_cast<double>(fmm_.mesh().num_vertices());
  return bytes + fmm_.mesh().num_vertices() / 8 +
         static_cast<std::size_t>(
             share * static_cast<double>(fmm_.mesh().memory_bytes() + fmm_.memory_bytes()));
}

absl::StatusOr<ReferenceAndField> OpenBoundarySolver::ComputeWithReference(
    std::span<const SurfacePoint> sources, const OpenBoundaryOptions& options) const {
  FastMarchingOptions reference_options;
  reference_options.max_distance = options.max_distance;
  reference_options.execution = options.execution;
  ReferenceAndField both;
  const int threads = ResolveThreadCount(options.execution.threads);
  if (!UsesFilledDomain(options) || threads < 2) {
    ASSIGN_OR_RETURN(both.reference, fmm_.Compute(sources, reference_options));
    ASSIGN_OR_RETURN(both.field, Compute(sources, both.reference, options));
    return both;
  }
  // The reference on one thread and the filled domain's march (and the domain's build, if this
  // query is the first) on the others, once the options are known to be good.
  RETURN_IF_ERROR(ValidateSources(fmm_.mesh(), sources));
  RETURN_IF_ERROR(ValidateMaxDistance(options.max_distance));
  RETURN_IF_ERROR(ValidateLambda(options.lambda));
  FilledDomainMarch march;
  OpenBoundaryOptions march_options = options;
  march_options.execution = options.execution.WithThreads(threads - 1);
  reference_options.execution = options.execution.WithThreads(1);
  RETURN_IF_ERROR(ParallelFor(2, 2, [&](std::size_t part) -> absl::Status {
    if (part == 0) {
      ASSIGN_OR_RETURN(both.reference, fmm_.Compute(sources, reference_options));
    } else {
      ASSIGN_OR_RETURN(march, MarchFilledDomain(sources, march_options));
    }
    return absl::OkStatus();
  }));
  ASSIGN_OR_RETURN(both.field, Correct(sources, both.reference, options, &march));
  return both;
}

absl::StatusOr<OpenBoundaryField> OpenBoundarySolver::Compute(
    std::span<const SurfacePoint> sources, const OpenBoundaryOptions& options) const {
  ASSIGN_OR_RETURN(ReferenceAndField both, ComputeWithReference(sources, options));
  return std::move(both.field);
}

bool OpenBoundarySolver::UsesFilledDomain(const OpenBoundaryOptions& options) const {
  return options.patch_model == PatchModel::kMarchedFill && fmm_.mesh().has_boundary();
}

absl::StatusOr<OpenBoundaryField> OpenBoundarySolver::Compute(
    std::span<const SurfacePoint> sources, const DistanceField& reference,
    const OpenBoundaryOptions& options) const {
  return Correct(sources, reference, options, nullptr);
}

absl::StatusOr<OpenBoundaryField> OpenBoundarySolver::Correct(
    std::span<const SurfacePoint> sources, const DistanceField& reference,
    const OpenBoundaryOptions& options, const FilledDomainMarch* march) const {
  const TriangleMesh& mesh = fmm_.mesh();
  RETURN_IF_ERROR(ValidateSources(mesh, sources));
  RETURN_IF_ERROR(ValidateMaxDistance(options.max_distance));
  RETURN_IF_ERROR(ValidateLambda(options.lambda));
  if (std::isnan(options.max_filled_curvature) || options.max_filled_curvature < 0) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "max filled curvature must be >= 0 (or +inf), got %g", options.max_filled_curvature));
  }
  if (std::isnan(options.max_fill_crease)) {
    return absl::InvalidArgumentError("max fill crease must be a number (or +inf), got NaN");
  }
  const std::size_t nv = mesh.num_vertices();
  if (reference.distance.size() != nv) {
    return absl::InvalidArgumentError(
        absl::StrFormat("reference field has %d values, but the mesh has %d vertices",
                        reference.distance.size(), nv));
  }
  if (mesh.has_boundary() && reference.boundary_shadow.size() != nv) {
    return absl::InvalidArgumentError(
        "reference field lacks the boundary shadow; compute it with FastMarchingSolver");
  }

  OpenBoundaryField result;
  result.distance = reference.distance;
  result.shadow.assign(nv, 0);
  result.unreached_count = reference.unreached_count;
  if (!mesh.has_boundary()) return result;  // nothing casts a shadow: the reference is exact

  const std::vector<double>& reference_distance = reference.distance;
  std::vector<std::uint8_t>& shadow = result.shadow;
  for (std::size_t v = 0; v < nv; ++v) {
    shadow[v] = reference.boundary_shadow[v] && std::isfinite(reference_distance[v]);
    result.shadow_count += shadow[v];
  }
  // The whole mesh is marched across the fills, so this runs even when nothing is in shadow.
  if (options.patch_model == PatchModel::kMarchedFill) {
    if (march != nullptr) {
      CombineWithReference(reference, *march, options, result);
    } else {
      ASSIGN_OR_RETURN(const FilledDomainMarch own, MarchFilledDomain(sources, options));
      CombineWithReference(reference, own, options, result);
    }
    return result;
  }

  if (result.shadow_count == 0) return result;

  const std::vector<double> chord = ChordToNearestSource(mesh, sources, shadow);

  // The holes whose rim the shadow reaches are the ones this query crosses (crossing offers
  // only to shadow vertices); their tables are built first, if this is the first query to need
  // them.
  std::vector<std::size_t> reached;
  for (std::size_t loop = 0; loop < holes_.size(); ++loop) {
    const std::vector<VertexId>& rim = holes_[loop].vertices();
    if (CrossingOf(holes_[loop], options) != Crossing::kNever && AnyInShadow(rim, shadow)) {
      reached.push_back(loop);
    }
  }
  RETURN_IF_ERROR(BuildTables(reached, options));
  std::vector<std::uint8_t> crossed(holes_.size(), 0);
  for (std::size_t loop : reached) {
    const HoleModel& hole = holes_[loop];
    if (CrossingOf(hole, options) == Crossing::kIfCalibrated &&
        hole.fill_calibration_sites() == 0) {
      continue;
    }
    crossed[loop] = 1;
  }
  for (std::size_t loop = 0; loop < holes_.size(); ++loop) {
    const std::vector<VertexId>& rim = holes_[loop].vertices();
    if (!AnyInShadow(rim, shadow)) continue;
    if (crossed[loop]) {
      ++result.holes_crossed;
    } else if (options.patch_model != PatchModel::kNone) {
      result.holes_left_open.push_back(absl::StrFormat(
          "loop %d (%d rim vertices, total curvature %.2f sr): %s", loop, rim.size(),
          holes_[loop].total_curvature(),
          !holes_[loop].usable() ? "not a disk-like hole of at most 4096 rim vertices"
                                 : "beyond the curvature gate"));
    }
  }

  // Everything outside the shadow is final; the shadow is re-marched from its border.
  MarchingFront front(mesh, fmm_.stencils(), UpdateRule::kVirtualSource);
  front.RestrictTargets(shadow);
  front.SeedSources(sources);  // marks them: a restart at a source is where the wave begins
  for (VertexId v = 0; v < nv; ++v) {
    if (!shadow[v]) front.SetAccepted(v, reference_distance[v]);
  }
  const double lambda = options.lambda;
  auto guarded_offer = [&](VertexId target, double value) {
    if (!shadow[target] || !std::isfinite(value)) return;
    value = std::min(std::max(value, chord[target]), reference_distance[target]);
    const double key = lambda * reference_distance[target] + (1 - lambda) * value;
    if (front.is_accepted(target)) {
      // Label correction: a vertex accepted early under the blended priority may still improve.
      if (value < front.distance(target) * (1 - 1e-12)) front.Reopen(target, value, key);
      return;
    }
    front.Offer(target, value, key);
  };
  // Adaptation 1: a boundary vertex never restarts the wave. Where plain FMM would pivot at one,
  // the wave continues straight past it (the wavefront value), or the candidate is dropped.
  auto relax = [&](VertexId v) {
    front.RelaxNeighbours<true>(v, [&](VertexId target, const Candidate& c) {
      if (c.pivot != kInvalidIndex && mesh.is_boundary_vertex(c.pivot) &&
          !front.is_frozen(c.pivot)) {
        guarded_offer(target, c.wavefront_value);
        return;
      }
      guarded_offer(target, c.value);
    });
  };
  // Adaptation 2 across the missing patch: a known rim vertex predicts the rest of its rim.
  auto bridge = [&](VertexId v) {
    const int loop = analysis_.boundary_loop_of_vertex[v];
    if (loop < 0 || !crossed[loop]) return;
    const HoleModel& hole = holes_[loop];
    const std::vector<VertexId>& rim = hole.vertices();
    const std::size_t i = hole.PositionOf(v);
    const double dv = front.distance(v);
    if (const double* row = hole.TableRow(i, options.patch_model)) {
      for (std::size_t j = 0; j < rim.size(); ++j) {
        if (j != i) guarded_offer(rim[j], dv + row[j]);
      }
      return;
    }
    for (std::size_t j = 0; j < rim.size(); ++j) {
      if (j != i) guarded_offer(rim[j], dv + hole.PatchDistance(i, j, options.patch_model));
    }
  };

  // Seed the shadow from its border and from every known rim vertex. This scans the whole mesh
  // (and bridges every rim vertex outside the shadow), so it polls too.
  for (VertexId v = 0; v < nv; ++v) {
    if ((v & (kCancelPollInterval - 1)) == 0) {
      RETURN_IF_ERROR(options.execution.CheckNotCancelled("distance computation"));
    }
    if (shadow[v] || !std::isfinite(reference_distance[v])) continue;
    bool borders_shadow = false;
    for (HalfedgeId corner : mesh.vertex_corners(v)) {
      for (VertexId u : mesh.triangle(TriangleMesh::face_of(corner))) borders_shadow |= shadow[u];
    }
    if (borders_shadow) relax(v);
    if (mesh.is_boundary_vertex(v)) bridge(v);
  }

  RETURN_IF_ERROR(MarchWithLabelCorrection(front,
                                           kMaxPopsPerShadowVertex * result.shadow_count + 1024,
                                           options.execution, [&](VertexId v) {
                                             relax(v);
                                             if (mesh.is_boundary_vertex(v)) bridge(v);
                                           }));

  for (VertexId v = 0; v < nv; ++v) {
    if (!shadow[v]) continue;
    // Shadow vertices the re-march could not reach keep the reference value.
    const double d = front.is_accepted(v) ? front.distance(v) : reference_distance[v];
    result.distance[v] = std::min(d, reference_distance[v]);
    if (result.distance[v] < reference_distance[v]) ++result.corrected_count;
  }
  return result;
}

absl::StatusOr<OpenBoundarySolver::FilledDomainMarch> OpenBoundarySolver::MarchFilledDomain(
    std::span<const SurfacePoint> sources, const OpenBoundaryOptions& options) const {
  const TriangleMesh& mesh = fmm_.mesh();
  RETURN_IF_ERROR(ValidateSources(mesh, sources));
  RETURN_IF_ERROR(ValidateMaxDistance(options.max_distance));
  const std::size_t nv = mesh.num_vertices();
  ASSIGN_OR_RETURN(const FilledDomain* built, BuildDomain(options.execution));
  const FilledDomain& domain = *built;
  const ExtendedMesh& march_mesh = domain.mesh();
  const std::size_t nd = march_mesh.num_vertices();

  // The march covers the whole domain, not only the shadow: a path across a fill can be
  // shorter than the reference at vertices the reference never routed around a hole (those
  // beside it, whose wave ran along the rim), and marching only the shadow measured a median
  // E_hole ratio of 0.167 against 0.144 for the whole domain (setting B, docs/algorithm.md).
  // Targets: every vertex of the mesh, and the fills of the crossed holes (marched, never
  // output).
  FilledDomainMarch march;
  march.crossed.assign(domain.holes().size(), 0);
  std::vector<std::uint8_t> target(nd, 0);
  std::fill(target.begin(), target.begin() + static_cast<std::ptrdiff_t>(nv), 1);
  for (std::size_t h = 0; h < domain.holes().size(); ++h) {
    const DomainHole& hole = domain.holes()[h];
    march.crossed[h] = CrossesFilledHole(hole, options);
    if (!march.crossed[h]) continue;
    for (std::size_t k = 0; k < hole.vertex_count; ++k) target[hole.first_vertex + k] = 1;
  }
  // The chord guard holds at every target, fill vertices included (the domain keeps the mesh's
  // vertices and faces, so the sources are the same points).
  const std::vector<double> chord = ChordToNearestSource(march_mesh, sources, target);
  // A rim vertex of a hole left open is still a boundary vertex: adaptation 1 applies there.
  std::vector<std::uint8_t> open_rim(nv, 0);
  for (std::size_t h = 0; h < domain.holes().size(); ++h) {
    if (march.crossed[h]) continue;
    for (VertexId v : analysis_.boundary_loops[domain.holes()[h].loop].vertices) open_rim[v] = 1;
  }

  MarchingFront front(march_mesh, domain.stencils(), UpdateRule::kVirtualSource);
  front.RestrictTargets(target);
  front.SeedSources(sources);
  // The queue runs in distance order, whatever lambda: the march corrects labels until no value
  // improves, so its field does not depend on the order (setting B median E_hole ratio 0.141
  // under the paper's blend at lambda 0.5, 0.142 in distance order; the held-out meshes the
  // same to three digits), while the blend accepts the vertices behind a hole in an order their
  // values do not follow and corrects them again: bench/hole_scale's march 7.8 x plain FMM at
  // lambda 0.5 once its winding slot was crossed, 1.7 x in distance order (docs/algorithm.md).
  // Nor does it read the reference: the values are clamped to it afterwards (setting B median
  // 0.141 either way), so the reference and this march can run side by side.
  // `t` is a target: RelaxNeighbours visits no other (the front holds the mask).
  auto guarded_offer = [&](VertexId t, double value) {
    if (!(value <= options.max_distance)) return;
    value = std::max(value, chord[t]);
    if (front.is_accepted(t)) {
      // Label correction: a value a later crossing lowers is lowered, and what it reaches after.
      if (value < front.distance(t) * (1 - 1e-12)) front.Reopen(t, value, value);
      return;
    }
    front.Offer(t, value, value);
  };

  RETURN_IF_ERROR(MarchWithLabelCorrection(
      front, kMaxPopsPerShadowVertex * nd + 1024, options.execution, [&](VertexId v) {
        front.RelaxNeighbours<true>(v, [&](VertexId t, const Candidate& c) {
          // Adaptation 1 at the holes left open: the wave goes on straight past their rim.
          if (c.pivot != kInvalidIndex && c.pivot < nv && open_rim[c.pivot] &&
              !front.is_frozen(c.pivot)) {
            guarded_offer(t, c.wavefront_value);
            return;
          }
          guarded_offer(t, c.value);
        });
      }));
  march.distance.assign(nd, kInfinity);
  for (std::size_t v = 0; v < nd; ++v) {
    const VertexId u = static_cast<VertexId>(v);
    if (target[v] && front.is_accepted(u)) march.distance[v] = front.distance(u);
  }
  return march;
}

void OpenBoundarySolver::CombineWithReference(const DistanceField& reference,
                                              const FilledDomainMarch& march,
                                              const OpenBoundaryOptions& options,
                                              OpenBoundaryField& result) const {
  const std::size_t nv = fmm_.mesh().num_vertices();
  const std::vector<double>& reference_distance = reference.distance;
  const FilledDomain& domain = *filled_domain();
  // What the query says of the holes its shadow reaches: how many it crossed, and why it did not
  // cross the others.
  for (std::size_t h = 0; h < domain.holes().size(); ++h) {
    const DomainHole& hole = domain.holes()[h];
    if (!AnyInShadow(analysis_.boundary_loops[hole.loop].vertices, result.shadow)) continue;
    if (march.crossed[h]) {
      ++result.holes_crossed;
      continue;
    }
    std::string reason = hole.open_reason;
    if (hole.filled) {
      reason = hole.rim_crease > options.max_fill_crease
                   ? absl::StrFormat(
                         "its fill leaves %.2f sr of curvature on its rim (beyond "
                         "%.2f): it lies flatter than the surface around it",
                         hole.rim_crease, options.max_fill_crease)
                   : "beyond the curvature gate";
    }
    result.holes_left_open.push_back(absl::StrFormat(
        "loop %d (%d rim vertices, total curvature %.2f sr): %s", hole.loop,
        analysis_.boundary_loops[hole.loop].vertices.size(), hole.total_curvature, reason));
  }
  result.corrected_count = 0;
  for (VertexId v = 0; v < nv; ++v) {
    // Beyond max_distance of the reference the field reports +inf, as plain FMM's does.
    if (!std::isfinite(reference_distance[v])) continue;
    result.distance[v] = std::min(march.distance[v], reference_distance[v]);
    if (result.distance[v] < reference_distance[v]) ++result.corrected_count;
  }
  result.fill_distance.assign(march.distance.size() - nv, kInfinity);
  for (std::size_t h = 0; h < domain.holes().size(); ++h) {
    if (!march.crossed[h]) continue;
    const DomainHole& hole = domain.holes()[h];
    for (std::size_t k = 0; k < hole.vertex_count; ++k) {
      const std::size_t v = hole.first_vertex + k;
      result.fill_distance[v - nv] = march.distance[v];
    }
  }
}

}  // namespace geodesic
