#include "core/fill_calibration.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>
#include <optional>
#include <queue>
#include <utility>
#include <vector>

#include "core/fast_marching.h"
#include "core/hole_fill.h"
#include "core/parallel_for.h"
#include "core/status_macros.h"

namespace geodesic {
namespace {

// Where the calibration disks sit, in hole radii from the rim, and how far the local copy
// reaches: a disk of one radius centred 1.5 radii out spans 0.5 to 2.5 radii (the copy is cut
// by distance along edges, which overestimates the geodesic one, hence the margin).
constexpr double kSiteDistance = 1.5;
constexpr double kSiteBand = 0.2;
constexpr double kRegionReach = 3.5;
// Rim vertices of a calibration disk marched on the true surface.
constexpr std::size_t kMarchedRimVertices = 8;
// How far the true distances from a calibration disk's rim are marched, in hole radii. Every pair
// across the disk is joined through its centre by a path of about 2 radii (the rim lies just
// outside the geodesic ball of one radius), so marching farther measures nothing more.
constexpr double kTruthReach = 3;

constexpr char kWhat[] = "hole fill calibration";

// The surface within `reach` of the loop (graph distance along edges, which is never shorter
// than the geodesic one), as a mesh of its own, renumbered, with the loop in that numbering.
struct LocalSurface {
  TriangleMesh mesh;
  std::vector<VertexId> rim;  // the loop, in local numbering
};

absl::StatusOr<LocalSurface> CopyNeighbourhood(const TriangleMesh& mesh,
                                               const std::vector<VertexId>& loop, double reach,
                                               const ExecutionContext& execution) {
  std::vector<double> distance(mesh.num_vertices(), kInfinity);
  using Entry = std::pair<double, VertexId>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> queue;
  for (VertexId v : loop) {
    distance[v] = 0;
    queue.push({0, v});
  }
  std::vector<VertexId> reached;
  while (!queue.empty()) {
    const auto [d, v] = queue.top();
    queue.pop();
    if (d > distance[v]) continue;
    if ((reached.size() & (kCancelPollInterval - 1)) == 0) {
      RETURN_IF_ERROR(execution.CheckNotCancelled(kWhat));
    }
    reached.push_back(v);
    for (HalfedgeId corner : mesh.vertex_corners(v)) {
      const Triangle& t = mesh.triangle(TriangleMesh::face_of(corner));
      for (VertexId u : t) {
        const double du = d + Distance(mesh.position(v), mesh.position(u));
        if (du < distance[u] && du <= reach) {
          distance[u] = du;
          queue.push({du, u});
        }
      }
    }
  }
  std::vector<VertexId> local_of(mesh.num_vertices(), kInvalidIndex);
  std::vector<Vec3> positions;
  for (VertexId v : reached) {
    local_of[v] = static_cast<VertexId>(positions.size());
    positions.push_back(mesh.position(v));
  }
  std::vector<Triangle> triangles;
  for (FaceId f = 0; f < mesh.num_faces(); ++f) {
    const Triangle& t = mesh.triangle(f);
    if (local_of[t[0]] != kInvalidIndex && local_of[t[1]] != kInvalidIndex &&
        local_of[t[2]] != kInvalidIndex) {
      triangles.push_back({local_of[t[0]], local_of[t[1]], local_of[t[2]]});
    }
  }
  ASSIGN_OR_RETURN(TriangleMesh local,
                   TriangleMesh::Create(std::move(positions), std::move(triangles)));
  LocalSurface surface{std::move(local), {}};
  for (VertexId v : loop) surface.rim.push_back(local_of[v]);
  return surface;
}

// True distance over fill distance for the pairs across one calibration disk centred at
// `centre`; empty when the disk does not fit (touches a boundary, leaves a non-manifold cut).
// The only error is Cancelled.
absl::StatusOr<std::vector<double>> MeasureDisk(const TriangleMesh& surface,
                                                const FastMarchingSolver& solver, VertexId centre,
                                                double radius, const ExecutionContext& execution,
                                                bool direct_solve) {
  const std::vector<double> does_not_fit;
  const SurfacePoint c = SurfacePoint::AtVertex(centre);
  FastMarchingOptions ball_options;
  ball_options.max_distance = radius;
  ball_options.execution = execution;
  const absl::StatusOr<DistanceField> ball = solver.Compute({&c, 1}, ball_options);
  if (absl::IsCancelled(ball.status())) return ball.status();
  if (!ball.ok()) return does_not_fit;
  std::vector<std::uint8_t> inside(surface.num_vertices(), 0);
  for (VertexId v = 0; v < surface.num_vertices(); ++v) {
    if (!std::isfinite(ball->distance[v])) continue;
    if (surface.is_boundary_vertex(v)) return does_not_fit;
    inside[v] = 1;
  }
  std::vector<Vec3> positions(surface.positions().begin(), surface.positions().end());
  std::vector<Triangle> kept;
  for (const Triangle& t : surface.triangles()) {
    if (!inside[t[0]] && !inside[t[1]] && !inside[t[2]]) kept.push_back(t);
  }
  const absl::StatusOr<TriangleMesh> cut =
      TriangleMesh::Create(std::move(positions), std::move(kept));
  if (!cut.ok()) return does_not_fit;
  RETURN_IF_ERROR(execution.CheckNotCancelled(kWhat));  // copying the surface took a while
  // The disk's rim: the one loop of the cut made of vertices that were interior before.
  const MeshAnalysis analysis = AnalyzeMesh(*cut);
  const BoundaryLoop* disk_rim = nullptr;
  for (const BoundaryLoop& loop : analysis.boundary_loops) {
    if (std::none_of(loop.vertices.begin(), loop.vertices.end(),
                     [&](VertexId v) { return surface.is_boundary_vertex(v); })) {
      if (disk_rim != nullptr) return does_not_fit;
      disk_rim = &loop;
    }
  }
  if (disk_rim == nullptr) return does_not_fit;
  const std::vector<VertexId>& rim = disk_rim->vertices;
  const std::size_t n = rim.size();
  std::vector<std::size_t> marched;
  for (std::size_t i = 0; i < n; i += std::max<std::size_t>(1, n / kMarchedRimVertices)) {
    marched.push_back(i);
  }
  HoleFillOptions fill_options;
  fill_options.execution = execution;
  fill_options.direct_solve = direct_solve;
  const absl::StatusOr<std::vector<double>> fill =
      FillDistancesFrom(*cut, *disk_rim, marched, fill_options);
  if (absl::IsCancelled(fill.status())) return fill.status();
  if (!fill.ok()) return does_not_fit;
  FastMarchingOptions truth_options;
  truth_options.max_distance = kTruthReach * radius;
  // Only the rim's values are read: each march can stop once it has them all.
  truth_options.stop_when_accepted = rim;
  truth_options.execution = execution;
  // One march per marched rim vertex, each writing its own ratios, joined in rim order.
  std::vector<std::vector<double>> ratios_from(marched.size());
  std::vector<std::uint8_t> failed(marched.size(), 0);
  RETURN_IF_ERROR(ParallelFor(marched.size(), execution.threads, [&](std::size_t k) {
    const std::size_t i = marched[k];
    const SurfacePoint p = SurfacePoint::AtVertex(rim[i]);
    const absl::StatusOr<DistanceField> truth = solver.Compute({&p, 1}, truth_options);
    if (absl::IsCancelled(truth.status())) return truth.status();
    if (!truth.ok()) {
      failed[k] = 1;
      return absl::OkStatus();
    }
    for (std::size_t j = 0; j < n; ++j) {
      const double across = (*fill)[k * n + j];
      const double true_distance = truth->distance[rim[j]];
      if (!AcrossTheLoop(i, j, n) || !(across > 0) || !std::isfinite(true_distance)) continue;
      ratios_from[k].push_back(true_distance / across);
    }
    return absl::OkStatus();
  }));
  if (std::any_of(failed.begin(), failed.end(), [](std::uint8_t f) { return f != 0; })) {
    return does_not_fit;
  }
  std::vector<double> ratios;
  for (const std::vector<double>& r : ratios_from) ratios.insert(ratios.end(), r.begin(), r.end());
  return ratios;
}

}  // namespace

absl::StatusOr<FillStretch> MeasureFillStretch(const TriangleMesh& mesh, const BoundaryLoop& loop,
                                               const FillStretchOptions& options) {
  FillStretch stretch;
  double perimeter = 0;
  const std::size_t n = loop.vertices.size();
  for (std::size_t i = 0; i < n; ++i) {
    perimeter +=
        Distance(mesh.position(loop.vertices[i]), mesh.position(loop.vertices[(i + 1) % n]));
  }
  const double radius = perimeter / (2 * std::numbers::pi);
  if (n < 3 || !(radius > 0)) return stretch;
  const absl::StatusOr<LocalSurface> local =
      CopyNeighbourhood(mesh, loop.vertices, kRegionReach * radius, options.execution);
  if (absl::IsCancelled(local.status())) return local.status();
  if (!local.ok()) return stretch;
  const TriangleMesh& surface = local->mesh;
  const FastMarchingSolver solver(surface);
  std::vector<SurfacePoint> rim_points;
  for (VertexId v : local->rim) rim_points.push_back(SurfacePoint::AtVertex(v));
  FastMarchingOptions reach;
  reach.max_distance = (kSiteDistance + kSiteBand) * radius;
  reach.execution = options.execution;
  const absl::StatusOr<DistanceField> from_rim = solver.Compute(rim_points, reach);
  if (absl::IsCancelled(from_rim.status())) return from_rim.status();
  if (!from_rim.ok()) return stretch;

  // Candidate centres in the band around kSiteDistance radii, best placed first.
  std::vector<std::pair<double, VertexId>> candidates;
  for (VertexId v = 0; v < surface.num_vertices(); ++v) {
    const double gap = std::abs(from_rim->distance[v] / radius - kSiteDistance);
    if (gap <= kSiteBand) candidates.push_back({gap, v});
  }
  std::sort(candidates.begin(), candidates.end());

  // The rule: take the candidates in order, skip those near a disk already measured, measure
  // the others, until enough sites or attempts. Which candidate comes next depends on whether
  // the last one fitted, so the rule is replayed over the disks measured so far; where it meets
  // one not measured yet, the next few it would need if that one (and each after it) did not
  // fit are measured too, side by side. The replay that meets no unmeasured disk is the rule's
  // result, whatever was measured ahead in vain.
  const std::size_t threads =
      static_cast<std::size_t>(ResolveThreadCount(options.execution.threads));
  std::vector<std::optional<std::vector<double>>> measured(candidates.size());
  std::vector<double> ratios;
  while (true) {
    std::vector<Vec3> centres;
    std::vector<std::size_t> to_measure;
    ratios.clear();
    stretch.sites = 0;
    stretch.attempts = 0;
    for (std::size_t k = 0; k < candidates.size() && to_measure.size() < threads; ++k) {
      if (stretch.sites >= options.sites || stretch.attempts >= options.max_attempts) break;
      // Disks apart from each other, so the sites sample different parts of the surroundings.
      const Vec3& p = surface.position(candidates[k].second);
      if (std::any_of(centres.begin(), centres.end(),
                      [&](const Vec3& c) { return Distance(c, p) < 1.5 * radius; })) {
        continue;
      }
      ++stretch.attempts;
      if (!measured[k].has_value()) {
        to_measure.push_back(k);
        continue;
      }
      if (!measured[k]->empty()) {
        centres.push_back(p);
        ratios.insert(ratios.end(), measured[k]->begin(), measured[k]->end());
        ++stretch.sites;
      }
    }
    if (to_measure.empty()) break;
    const int threads_per_disk =
        static_cast<int>(std::max<std::size_t>(1, threads / to_measure.size()));
    RETURN_IF_ERROR(ParallelFor(
        to_measure.size(), static_cast<int>(to_measure.size()), [&](std::size_t i) -> absl::Status {
          const std::size_t k = to_measure[i];
          ASSIGN_OR_RETURN(measured[k], MeasureDisk(surface, solver, candidates[k].second, radius,
                                                    options.execution.WithThreads(threads_per_disk),
                                                    options.direct_solve_fills));
          return absl::OkStatus();
        }));
  }
  if (ratios.empty()) return stretch;
  const std::size_t rank =
      std::min(ratios.size() - 1,
               static_cast<std::size_t>(options.confidence * static_cast<double>(ratios.size())));
  std::nth_element(ratios.begin(), ratios.begin() + rank, ratios.end());
  stretch.factor = std::clamp(ratios[rank], 1.0, options.max_factor);
  return stretch;
}

}  // namespace geodesic
