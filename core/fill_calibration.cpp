#include "core/fill_calibration.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <numbers>
#include <optional>
#include <queue>
#include <unordered_map>
#include <unordered_set>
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
// Every threshold the calibration decides on (how far a disk, a band or a copy reaches) is
// widened by this relative margin, and candidate centres whose distances tie within it are
// ordered by vertex: on a symmetric surface many vertices sit exactly at a threshold, and without
// the margin rounding would decide them differently once the mesh is in other units, so the
// factor, and every distance across the fill, would not scale with the mesh.
constexpr double kTieMargin = 1e-9;
constexpr double kWiden = 1 + kTieMargin;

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
        if (du < distance[u] && du <= reach * kWiden) {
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
  // The faces with every vertex reached, in the mesh's face order: each is found once, at its
  // first corner, among the faces around the reached vertices (not by a pass over the whole
  // mesh, so the copy costs what the neighbourhood holds).
  std::vector<FaceId> faces;
  for (VertexId v : reached) {
    for (HalfedgeId corner : mesh.vertex_corners(v)) {
      const FaceId f = TriangleMesh::face_of(corner);
      const Triangle& t = mesh.triangle(f);
      if (t[0] == v && local_of[t[1]] != kInvalidIndex && local_of[t[2]] != kInvalidIndex) {
        faces.push_back(f);
      }
    }
  }
  std::sort(faces.begin(), faces.end());
  std::vector<Triangle> triangles;
  triangles.reserve(faces.size());
  for (FaceId f : faces) {
    const Triangle& t = mesh.triangle(f);
    triangles.push_back({local_of[t[0]], local_of[t[1]], local_of[t[2]]});
  }
  ASSIGN_OR_RETURN(TriangleMesh local,
                   TriangleMesh::Create(std::move(positions), std::move(triangles)));
  LocalSurface surface{std::move(local), {}};
  for (VertexId v : loop) surface.rim.push_back(local_of[v]);
  return surface;
}

// Whether the faces around v that are not `removed` form one fan (are connected through the
// edges at v), as a mesh without the removed faces must have them (TriangleMesh::Create).
bool KeptFacesFormOneFan(const TriangleMesh& surface, const std::vector<std::uint8_t>& removed,
                         VertexId v) {
  std::vector<HalfedgeId> kept, stack;
  for (HalfedgeId corner : surface.vertex_corners(v)) {
    if (!removed[TriangleMesh::face_of(corner)]) kept.push_back(corner);
  }
  if (kept.empty()) return true;
  std::vector<FaceId> reached{TriangleMesh::face_of(kept[0])};
  stack.push_back(kept[0]);
  while (!stack.empty()) {
    const HalfedgeId c = stack.back();
    stack.pop_back();
    const FaceId f = TriangleMesh::face_of(c);
    // The two edges of face f at v: v -> next (half-edge c) and prev -> v.
    for (HalfedgeId e : {c, 3 * f + (c % 3 + 2) % 3}) {
      const HalfedgeId o = surface.opposite(e);
      if (o == kInvalidIndex) continue;
      const FaceId g = TriangleMesh::face_of(o);
      if (removed[g] || std::find(reached.begin(), reached.end(), g) != reached.end()) continue;
      reached.push_back(g);
      const Triangle& u = surface.triangle(g);
      stack.push_back(3 * g + (u[0] == v ? 0 : (u[1] == v ? 1 : 2)));
    }
  }
  return reached.size() == kept.size();
}

// True distance over fill distance for the pairs across one calibration disk centred at
// `centre`; empty when the disk does not fit (touches a boundary, leaves a non-manifold cut).
// The only error is Cancelled.
absl::StatusOr<std::vector<double>> MeasureDisk(const TriangleMesh& surface,
                                                const FastMarchingSolver& solver, VertexId centre,
                                                double radius, const ExecutionContext& execution,
                                                bool direct_solve, const FillShapeOptions& shape) {
  const std::vector<double> does_not_fit;
  const SurfacePoint c = SurfacePoint::AtVertex(centre);
  FastMarchingOptions ball_options;
  ball_options.max_distance = radius * kWiden;
  ball_options.execution = execution;
  const absl::StatusOr<DistanceField> ball = solver.Compute({&c, 1}, ball_options);
  if (absl::IsCancelled(ball.status())) return ball.status();
  if (!ball.ok()) return does_not_fit;
  std::vector<VertexId> inside;
  for (VertexId v = 0; v < surface.num_vertices(); ++v) {
    if (!std::isfinite(ball->distance[v])) continue;
    if (surface.is_boundary_vertex(v)) return does_not_fit;
    inside.push_back(v);
  }
  const std::optional<DiskCut> cut = CutOutDisk(surface, inside);
  if (!cut.has_value()) return does_not_fit;
  RETURN_IF_ERROR(execution.CheckNotCancelled(kWhat));
  const std::vector<VertexId>& rim = cut->rim.vertices;
  const std::size_t n = rim.size();
  std::vector<std::size_t> marched;
  for (std::size_t i = 0; i < n; i += std::max<std::size_t>(1, n / kMarchedRimVertices)) {
    marched.push_back(i);
  }
  HoleFillOptions fill_options;
  fill_options.execution = execution;
  fill_options.direct_solve = direct_solve;
  fill_options.shape = shape;
  fill_options.absent_faces = cut->removed;
  const absl::StatusOr<std::vector<double>> fill =
      FillDistancesFrom(surface, cut->rim, marched, fill_options);
  if (absl::IsCancelled(fill.status())) return fill.status();
  if (!fill.ok()) return does_not_fit;
  FastMarchingOptions truth_options;
  truth_options.max_distance = kTruthReach * radius * kWiden;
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

std::optional<DiskCut> CutOutDisk(const TriangleMesh& surface, std::span<const VertexId> inside) {
  DiskCut cut;
  cut.removed.assign(surface.num_faces(), 0);
  std::size_t removed_count = 0;
  std::vector<FaceId> removed_faces;
  for (VertexId v : inside) {
    for (HalfedgeId corner : surface.vertex_corners(v)) {
      const FaceId f = TriangleMesh::face_of(corner);
      if (cut.removed[f]) continue;
      cut.removed[f] = 1;
      ++removed_count;
      removed_faces.push_back(f);
    }
  }
  if (removed_count == surface.num_faces()) return std::nullopt;
  // The cut's new boundary: the kept half-edges across from a removed face; only their vertices
  // can have lost the single fan of their faces.
  std::vector<HalfedgeId> rim_halfedges;
  for (FaceId f : removed_faces) {
    for (int k = 0; k < 3; ++k) {
      const HalfedgeId o = surface.opposite(TriangleMesh::halfedge(f, k));
      if (o != kInvalidIndex && !cut.removed[TriangleMesh::face_of(o)]) rim_halfedges.push_back(o);
    }
  }
  std::sort(rim_halfedges.begin(), rim_halfedges.end());
  std::unordered_map<VertexId, std::array<VertexId, 2>> neighbours;
  for (HalfedgeId h : rim_halfedges) {
    const Triangle& t = surface.triangle(TriangleMesh::face_of(h));
    const VertexId a = t[h % 3], b = t[(h % 3 + 1) % 3];
    for (auto [from, to] : {std::pair{a, b}, std::pair{b, a}}) {
      auto [it, inserted] = neighbours.try_emplace(from, std::array{kInvalidIndex, kInvalidIndex});
      if (inserted && !KeptFacesFormOneFan(surface, cut.removed, from)) return std::nullopt;
      (it->second[0] == kInvalidIndex ? it->second[0] : it->second[1]) = to;
    }
  }
  // A vertex interior before has only new boundary edges: a loop of such vertices is traced
  // along them alone; one that reaches a vertex of the surface's boundary is not the disk's rim.
  std::unordered_set<VertexId> visited;
  bool found = false;
  for (HalfedgeId h : rim_halfedges) {
    const Triangle& t = surface.triangle(TriangleMesh::face_of(h));
    const VertexId start = t[h % 3];
    if (surface.is_boundary_vertex(start) || visited.count(start) != 0) continue;
    BoundaryLoop loop;
    VertexId previous = start;
    VertexId current = t[(h % 3 + 1) % 3];
    loop.vertices.push_back(start);
    visited.insert(start);
    loop.perimeter += Distance(surface.position(start), surface.position(current));
    bool interior_before = true;
    while (current != start && visited.count(current) == 0) {
      if (surface.is_boundary_vertex(current)) {
        interior_before = false;
        break;
      }
      visited.insert(current);
      loop.vertices.push_back(current);
      const std::array<VertexId, 2>& slots = neighbours.at(current);
      const VertexId next = slots[0] != previous ? slots[0] : slots[1];
      if (next == kInvalidIndex) return std::nullopt;  // unreachable for a valid cut
      loop.perimeter += Distance(surface.position(current), surface.position(next));
      previous = current;
      current = next;
    }
    // A trace that stopped at a vertex visited before ran into a loop that reaches the boundary
    // and was traced from its other end.
    if (!interior_before || current != start) continue;
    if (found) return std::nullopt;
    found = true;
    cut.rim = std::move(loop);
  }
  if (!found) return std::nullopt;
  return cut;
}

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
  reach.max_distance = (kSiteDistance + kSiteBand) * radius * kWiden;
  reach.execution = options.execution;
  const absl::StatusOr<DistanceField> from_rim = solver.Compute(rim_points, reach);
  if (absl::IsCancelled(from_rim.status())) return from_rim.status();
  if (!from_rim.ok()) return stretch;

  // Candidate centres in the band around kSiteDistance radii, best placed first.
  std::vector<std::pair<double, VertexId>> candidates;
  for (VertexId v = 0; v < surface.num_vertices(); ++v) {
    const double gap = std::abs(from_rim->distance[v] / radius - kSiteDistance);
    // The gap in units of the margin, rounded: ties within it are ordered by vertex.
    if (gap <= kSiteBand + kTieMargin) candidates.push_back({std::round(gap / kTieMargin), v});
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
                      [&](const Vec3& c) { return Distance(c, p) * kWiden < 1.5 * radius; })) {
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
          ASSIGN_OR_RETURN(measured[k],
                           MeasureDisk(surface, solver, candidates[k].second, radius,
                                       options.execution.WithThreads(threads_per_disk),
                                       options.direct_solve_fills, options.fill_shape));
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
