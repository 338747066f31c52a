// Punching geodesic holes into a mesh; see hole_punching.h.
//
// One placement attempt:
//   1. Draw centre vertices with a seeded std::mt19937_64 (its output sequence is fixed by the
//      C++ standard; indices are derived from it here, not with std::uniform_int_distribution,
//      whose algorithm is implementation-defined), and accept a centre when
//        - its plain-FMM distance to the keep vertex is at least radius + margin, and no vertex
//          of a face around the keep vertex lies in its ball (so the keep vertex stays interior);
//        - its distance to every earlier centre exceeds 2 * radius + margin (the balls and the
//          band of faces removed around them cannot touch, so holes never merge);
//        - its distance to every boundary vertex the mesh already has is at least
//          radius + margin (a new hole never merges with an existing one).
//      margin is one mean edge length: a face with one vertex inside a ball is removed, so a
//      hole reaches about one edge beyond its ball.
//   2. Remove every face with a vertex in a ball (plain-FMM distance from the centre < radius).
//   3. Remove faces until every vertex is manifold again (its remaining faces form one fan):
//      the smaller fans at such a vertex go. Edges stay manifold automatically, since the
//      remainder is a subset of a valid mesh.
//   4. Keep the largest edge-connected component, compact and rebuild the mesh.
//   5. Check the result: the keep vertex survived away from the boundary, and every hole left
//      exactly one new boundary loop (a ball that cut off a thin part, or one whose hole
//      dropped out with a smaller component, fails this).
// A failed attempt starts again with fresh centres from the same generator, a bounded number of
// times, so the outcome is a deterministic function of the mesh and the options.
#include "core/hole_punching.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <numeric>
#include <random>
#include <utility>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/fast_marching.h"
#include "core/status_macros.h"

namespace geodesic {
namespace {

// Placement attempts, and centre draws per attempt per hole (plus a constant, so that one hole
// on a crowded mesh still gets a fair number of tries).
constexpr int kMaxPlacementAttempts = 8;
constexpr int kDrawsPerHole = 32;
constexpr int kExtraDrawsPerAttempt = 64;
// An attempt also ends after this many rejected draws in a row, so an impossible hole count
// fails quickly instead of spending kDrawsPerHole draws on every hole.
constexpr int kMaxConsecutiveRejections = 512;

// An unbiased index in [0, n) from the 64-bit generator: draws below 2^64 mod n are rejected,
// so every residue is equally likely. The same seed gives the same indices on every platform.
std::uint64_t UniformIndex(std::mt19937_64& rng, std::uint64_t n) {
  const std::uint64_t threshold = (0 - n) % n;  // 2^64 mod n
  while (true) {
    const std::uint64_t x = rng();
    if (x >= threshold) return x % n;
  }
}

double TriangleArea(const TriangleMesh& mesh, const Triangle& t) {
  const Vec3& a = mesh.position(t[0]);
  return 0.5 * Norm(Cross(mesh.position(t[1]) - a, mesh.position(t[2]) - a));
}

double MeanEdgeLength(const TriangleMesh& mesh) {
  double sum = 0;
  std::size_t count = 0;
  for (HalfedgeId h = 0; h < 3 * mesh.num_faces(); ++h) {
    const HalfedgeId o = mesh.opposite(h);
    if (o != kInvalidIndex && o < h) continue;  // count each interior edge once
    sum += mesh.edge_length(h);
    ++count;
  }
  return count == 0 ? 0 : sum / static_cast<double>(count);
}

// Minimal union-find over dense indices.
class DisjointSets {
 public:
  explicit DisjointSets(std::size_t n) : parent_(n) {
    std::iota(parent_.begin(), parent_.end(), 0);
  }
  std::size_t Find(std::size_t i) {
    while (parent_[i] != i) {
      parent_[i] = parent_[parent_[i]];
      i = parent_[i];
    }
    return i;
  }
  void Union(std::size_t a, std::size_t b) {
    a = Find(a);
    b = Find(b);
    if (a != b) parent_[std::max(a, b)] = std::min(a, b);
  }

 private:
  std::vector<std::size_t> parent_;
};

// Number of connected components of the graph of boundary edges (a vertex where two loops touch
// joins them, which is what "holes merged" means here).
std::size_t CountBoundaryLoops(const TriangleMesh& mesh) {
  DisjointSets sets(mesh.num_vertices());
  std::vector<std::uint8_t> on_boundary(mesh.num_vertices(), 0);
  for (HalfedgeId h = 0; h < 3 * mesh.num_faces(); ++h) {
    if (mesh.opposite(h) != kInvalidIndex) continue;
    const Triangle& t = mesh.triangle(TriangleMesh::face_of(h));
    const VertexId a = t[h % 3];
    const VertexId b = t[(h + 1) % 3];
    sets.Union(a, b);
    on_boundary[a] = on_boundary[b] = 1;
  }
  std::size_t loops = 0;
  for (VertexId v = 0; v < mesh.num_vertices(); ++v) {
    if (on_boundary[v] && sets.Find(v) == v) ++loops;
  }
  return loops;
}

// Everything a placement attempt needs about the input mesh, computed once.
struct PunchContext {
  PunchContext(const TriangleMesh& mesh, const HolePunchOptions& options)
      : mesh(mesh), options(options), solver(mesh) {}

  const TriangleMesh& mesh;
  const HolePunchOptions& options;
  FastMarchingSolver solver;
  double radius = 0;
  double margin = 0;
  std::vector<VertexId> candidates;  // vertices referenced by a face, in index order
  std::vector<VertexId> boundary_vertices;
  // Boundary loops of the input, and the vertex of each loop with the smallest index (to tell
  // whether the loop survived in the kept component).
  std::vector<VertexId> loop_representatives;
  // Plain-FMM distance from the keep vertex, computed up to radius + margin; empty without one.
  std::vector<double> keep_distance;
  std::vector<VertexId> keep_ring;  // the keep vertex and its neighbours
};

// Accepted hole centres and, per vertex, whether it lies in one of their balls.
struct Placement {
  std::vector<VertexId> centers;
  std::vector<std::uint8_t> in_ball;
};

// Draws centres until `num_holes` are accepted, the draw budget runs out, or too many draws in a
// row were rejected (the surface is full).

absl::StatusOr<Placement> PlaceCenters(const PunchContext& ctx, std::mt19937_64& rng) {
  const TriangleMesh& mesh = ctx.mesh;
  const int num_holes = ctx.options.num_holes;
  const double separation = 2 * ctx.radius + ctx.margin;
  const double keep_clearance = ctx.radius + ctx.margin;

  Placement placement;
  placement.in_ball.assign(mesh.num_vertices(), 0);
  const long long budget =
      static_cast<long long>(kDrawsPerHole) * num_holes + kExtraDrawsPerAttempt;
  FastMarchingOptions fmm_options;
  // Distances beyond the separation decide nothing, so the march stops there.
  fmm_options.max_distance = separation;

  int consecutive_rejections = 0;
  long long draws = 0;
  for (; draws < budget && consecutive_rejections < kMaxConsecutiveRejections &&
         static_cast<int>(placement.centers.size()) < num_holes;
       ++draws) {
    ++consecutive_rejections;  // reset below when the centre is accepted
    const VertexId c = ctx.candidates[UniformIndex(rng, ctx.candidates.size())];
    // Cheap pre-filter from the keep vertex's field, before marching from the candidate.
    if (!ctx.keep_distance.empty() && ctx.keep_distance[c] < keep_clearance) continue;

    const SurfacePoint source = SurfacePoint::AtVertex(c);
    ASSIGN_OR_RETURN(const DistanceField field, ctx.solver.Compute({&source, 1}, fmm_options));
    const std::vector<double>& d = field.distance;

    bool accepted = true;
    for (VertexId earlier : placement.centers) {
      if (d[earlier] <= separation) accepted = false;
    }
    for (VertexId v : ctx.keep_ring) {
      if (d[v] < ctx.radius) accepted = false;
    }
    for (VertexId b : ctx.boundary_vertices) {
      if (d[b] < keep_clearance) accepted = false;
    }
    if (!accepted) continue;

    consecutive_rejections = 0;
    placement.centers.push_back(c);
    for (VertexId v = 0; v < mesh.num_vertices(); ++v) {
      if (d[v] < ctx.radius) placement.in_ball[v] = 1;
    }
  }
  if (static_cast<int>(placement.centers.size()) < num_holes) {
    return absl::FailedPreconditionError(absl::StrFormat(
        "placed only %d of %d holes in %d draws", placement.centers.size(), num_holes, draws));
  }
  return placement;
}

// At vertex v, the remaining faces around it grouped into fans (faces linked through a shared
// remaining edge at v). Returns the fan index per entry of mesh.vertex_corners(v), -1 for removed
// faces, and the number of fans.
int FansAround(const TriangleMesh& mesh, VertexId v, const std::vector<std::uint8_t>& face_kept,
               std::vector<int>& fan_of_corner) {
  const std::span<const HalfedgeId> corners = mesh.vertex_corners(v);
  DisjointSets sets(corners.size());
  for (std::size_t i = 0; i < corners.size(); ++i) {
    const FaceId f = TriangleMesh::face_of(corners[i]);
    if (!face_kept[f]) continue;
    const int k = static_cast<int>(corners[i] % 3);
    // The two edges of f at v: outgoing (corner k) and incoming (corner k + 2).
    for (const HalfedgeId h :
         {TriangleMesh::halfedge(f, k), TriangleMesh::halfedge(f, (k + 2) % 3)}) {
      const HalfedgeId o = mesh.opposite(h);
      if (o == kInvalidIndex || !face_kept[TriangleMesh::face_of(o)]) continue;
      for (std::size_t j = 0; j < corners.size(); ++j) {
        if (TriangleMesh::face_of(corners[j]) == TriangleMesh::face_of(o)) sets.Union(i, j);
      }
    }
  }
  fan_of_corner.assign(corners.size(), -1);
  int fans = 0;
  std::vector<int> fan_of_root(corners.size(), -1);
  for (std::size_t i = 0; i < corners.size(); ++i) {
    if (!face_kept[TriangleMesh::face_of(corners[i])]) continue;
    const std::size_t root = sets.Find(i);
    if (fan_of_root[root] < 0) fan_of_root[root] = fans++;
    fan_of_corner[i] = fan_of_root[root];
  }
  return fans;
}

// Removes faces until every vertex's remaining faces form a single fan. `dirty` lists the
// vertices that may have lost faces; at a vertex with several fans the largest survives (the
// first one in corner order on ties) and the others are removed, which dirties their vertices.
void RestoreVertexManifoldness(const TriangleMesh& mesh, std::vector<std::uint8_t>& face_kept,
                               std::vector<VertexId> dirty) {
  std::vector<int> fan_of_corner;
  while (!dirty.empty()) {
    const VertexId v = dirty.back();
    dirty.pop_back();
    const int fans = FansAround(mesh, v, face_kept, fan_of_corner);
    if (fans <= 1) continue;
    std::vector<int> fan_size(fans, 0);
    for (int fan : fan_of_corner) {
      if (fan >= 0) ++fan_size[fan];
    }
    const int largest =
        static_cast<int>(std::max_element(fan_size.begin(), fan_size.end()) - fan_size.begin());
    const std::span<const HalfedgeId> corners = mesh.vertex_corners(v);
    for (std::size_t i = 0; i < corners.size(); ++i) {
      if (fan_of_corner[i] < 0 || fan_of_corner[i] == largest) continue;
      const FaceId f = TriangleMesh::face_of(corners[i]);
      face_kept[f] = 0;
      for (VertexId u : mesh.triangle(f)) dirty.push_back(u);
    }
  }
}

// Keeps only the largest component of the remaining faces (connected through shared edges; the
// first one by face index on ties). Returns false when no face remains.
bool KeepLargestComponent(const TriangleMesh& mesh, std::vector<std::uint8_t>& face_kept) {
  DisjointSets sets(mesh.num_faces());
  for (HalfedgeId h = 0; h < 3 * mesh.num_faces(); ++h) {
    const HalfedgeId o = mesh.opposite(h);
    const FaceId f = TriangleMesh::face_of(h);
    if (o == kInvalidIndex || o < h || !face_kept[f] || !face_kept[TriangleMesh::face_of(o)]) {
      continue;
    }
    sets.Union(f, TriangleMesh::face_of(o));
  }
  std::vector<std::size_t> size(mesh.num_faces(), 0);
  std::size_t best_root = 0, best_size = 0;
  for (FaceId f = 0; f < mesh.num_faces(); ++f) {
    if (!face_kept[f]) continue;
    const std::size_t root = sets.Find(f);
    // Roots are the smallest face of their component, so ties go to the earliest component.
    if (++size[root] > best_size || (size[root] == best_size && root < best_root)) {
      best_size = size[root];
      best_root = root;
    }
  }
  if (best_size == 0) return false;
  for (FaceId f = 0; f < mesh.num_faces(); ++f) {
    if (face_kept[f] && sets.Find(f) != best_root) face_kept[f] = 0;
  }
  return true;
}

// One attempt: punch the placement's balls and clean up. A non-OK status is a failed attempt
// (FailedPrecondition) or an internal error.
absl::StatusOr<PunchedMesh> PunchPlacement(const PunchContext& ctx, const Placement& placement) {
  const TriangleMesh& mesh = ctx.mesh;
  std::vector<std::uint8_t> face_kept(mesh.num_faces(), 1);
  std::vector<VertexId> dirty;
  for (FaceId f = 0; f < mesh.num_faces(); ++f) {
    const Triangle& t = mesh.triangle(f);
    if (placement.in_ball[t[0]] || placement.in_ball[t[1]] || placement.in_ball[t[2]]) {
      face_kept[f] = 0;
      dirty.insert(dirty.end(), t.begin(), t.end());
    }
  }
  RestoreVertexManifoldness(mesh, face_kept, std::move(dirty));
  if (!KeepLargestComponent(mesh, face_kept)) {
    return absl::FailedPreconditionError("the holes removed every face");
  }

  std::vector<VertexId> original_vertex;
  std::vector<VertexId> new_vertex(mesh.num_vertices(), kInvalidIndex);
  for (FaceId f = 0; f < mesh.num_faces(); ++f) {
    if (!face_kept[f]) continue;
    for (VertexId v : mesh.triangle(f)) new_vertex[v] = 0;  // mark as used
  }
  std::vector<Vec3> positions;
  for (VertexId v = 0; v < mesh.num_vertices(); ++v) {
    if (new_vertex[v] == kInvalidIndex) continue;
    new_vertex[v] = static_cast<VertexId>(positions.size());
    positions.push_back(mesh.position(v));
    original_vertex.push_back(v);
  }
  std::vector<Triangle> triangles;
  for (FaceId f = 0; f < mesh.num_faces(); ++f) {
    if (!face_kept[f]) continue;
    const Triangle& t = mesh.triangle(f);
    triangles.push_back({new_vertex[t[0]], new_vertex[t[1]], new_vertex[t[2]]});
  }
  absl::StatusOr<TriangleMesh> punched =
      TriangleMesh::Create(std::move(positions), std::move(triangles));
  if (!punched.ok()) {
    // The cleanup guarantees a valid mesh; reaching this is a bug, reported as such.
    return absl::InternalError(
        absl::StrCat("hole punching produced an invalid mesh: ", punched.status().message()));
  }
  PunchedMesh result{.mesh = *std::move(punched),
                     .original_vertex = std::move(original_vertex),
                     .hole_centers = placement.centers,
                     .kept_vertex = std::nullopt};

  if (ctx.options.keep_vertex) {
    const VertexId kept = new_vertex[*ctx.options.keep_vertex];
    if (kept == kInvalidIndex) {
      return absl::FailedPreconditionError("the keep vertex fell outside the largest component");
    }
    if (result.mesh.is_boundary_vertex(kept)) {
      return absl::FailedPreconditionError("the keep vertex ended on a hole's rim");
    }
    result.kept_vertex = kept;
  }
  std::size_t surviving_loops = 0;
  for (VertexId r : ctx.loop_representatives) {
    if (new_vertex[r] != kInvalidIndex) ++surviving_loops;
  }
  const std::size_t loops = CountBoundaryLoops(result.mesh);
  if (loops != surviving_loops + placement.centers.size()) {
    return absl::FailedPreconditionError(
        absl::StrFormat("the holes left %d new boundary loops instead of %d",
                        loops - std::min(loops, surviving_loops), placement.centers.size()));
  }
  return result;
}

absl::Status ValidateOptions(const TriangleMesh& mesh, const HolePunchOptions& options) {
  if (options.num_holes < 1) {
    return absl::InvalidArgumentError(
        absl::StrFormat("num_holes must be at least 1, got %d", options.num_holes));
  }
  if (!(options.radius_fraction > 0 && options.radius_fraction <= 0.5)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("radius_fraction must be in (0, 0.5], got %g", options.radius_fraction));
  }
  if (options.keep_vertex) {
    const VertexId v = *options.keep_vertex;
    if (v >= mesh.num_vertices()) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "keep_vertex %d is out of range: the mesh has %d vertices", v, mesh.num_vertices()));
    }
    if (mesh.vertex_corners(v).empty()) {
      return absl::InvalidArgumentError(
          absl::StrFormat("keep_vertex %d is referenced by no face", v));
    }
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<PunchedMesh> PunchHoles(const TriangleMesh& mesh, const HolePunchOptions& options) {
  if (absl::Status status = ValidateOptions(mesh, options); !status.ok()) return status;

  PunchContext ctx(mesh, options);
  double area = 0;
  for (const Triangle& t : mesh.triangles()) area += TriangleArea(mesh, t);
  ctx.radius = options.radius_fraction * std::sqrt(area);
  ctx.margin = MeanEdgeLength(mesh);
  for (VertexId v = 0; v < mesh.num_vertices(); ++v) {
    if (!mesh.vertex_corners(v).empty()) ctx.candidates.push_back(v);
    if (mesh.is_boundary_vertex(v)) ctx.boundary_vertices.push_back(v);
  }
  if (mesh.has_boundary()) {
    DisjointSets loops(mesh.num_vertices());
    for (HalfedgeId h = 0; h < 3 * mesh.num_faces(); ++h) {
      if (mesh.opposite(h) != kInvalidIndex) continue;
      const Triangle& t = mesh.triangle(TriangleMesh::face_of(h));
      loops.Union(t[h % 3], t[(h + 1) % 3]);
    }
    for (VertexId b : ctx.boundary_vertices) {
      if (loops.Find(b) == b) ctx.loop_representatives.push_back(b);
    }
  }
  if (options.keep_vertex) {
    const VertexId keep = *options.keep_vertex;
    FastMarchingOptions keep_options;
    keep_options.max_distance = ctx.radius + ctx.margin;
    const SurfacePoint source = SurfacePoint::AtVertex(keep);
    ASSIGN_OR_RETURN(DistanceField field, ctx.solver.Compute({&source, 1}, keep_options));
    ctx.keep_distance = std::move(field.distance);
    ctx.keep_ring.push_back(keep);
    for (HalfedgeId corner : mesh.vertex_corners(keep)) {
      for (VertexId u : mesh.triangle(TriangleMesh::face_of(corner))) {
        if (u != keep) ctx.keep_ring.push_back(u);
      }
    }
  }

  std::mt19937_64 rng(options.seed);
  absl::Status last_failure;
  for (int attempt = 0; attempt < kMaxPlacementAttempts; ++attempt) {
    absl::StatusOr<Placement> placement = PlaceCenters(ctx, rng);
    if (!placement.ok()) {
      if (!absl::IsFailedPrecondition(placement.status())) return placement.status();
      last_failure = placement.status();
      continue;
    }
    absl::StatusOr<PunchedMesh> punched = PunchPlacement(ctx, *placement);
    if (punched.ok() || !absl::IsFailedPrecondition(punched.status())) return punched;
    last_failure = punched.status();
  }
  return absl::FailedPreconditionError(absl::StrFormat(
      "could not punch %d holes of radius %g (%g * sqrt(area))%s with seed %d in %d attempts; "
      "last attempt: %s",
      options.num_holes, ctx.radius, options.radius_fraction,
      options.keep_vertex ? absl::StrFormat(" away from vertex %d", *options.keep_vertex) : "",
      options.seed, kMaxPlacementAttempts, last_failure.message()));
}

}  // namespace geodesic
