#include "core/hole_fill.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <optional>
#include <unordered_map>
#include <unordered_set>
#include <utility>

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <Eigen/SparseLU>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/fast_marching.h"
#include "core/parallel_for.h"
#include "core/polygon_triangulation.h"
#include "core/status_macros.h"

namespace geodesic {
namespace {

constexpr double kTwoPi = 2 * std::numbers::pi;
// Rings stop when the next would have fewer vertices than this; the last ring is then fanned to
// one centre vertex.
constexpr std::size_t kMinRingVertices = 6;
// When the rim's spacing would exceed the vertex budget, the per-ring growth of the spacing is
// raised in these steps until the plan fits (or this cap is reached).
constexpr double kRingGrowthStep = 1.01;
constexpr double kMaxRingGrowth = 2.0;
// The smallest cotangent weight an edge keeps (FairingWeights::kCotangent), as the cotangent of
// an angle of about 87 degrees: edges opposite two obtuse angles would otherwise pull outward.
constexpr double kMinCotangentWeight = 0.05;
// Fairing iterations between two polls of the cancel callback.
constexpr std::size_t kCancelPollIterations = 16;

// One ring of the patch: its first vertex index and its vertices' angles around the disk,
// increasing, within [angles.front(), angles.front() + 2 pi).
struct Ring {
  std::size_t first = 0;
  std::vector<double> angles;
  std::size_t size() const { return angles.size(); }
};

// Triangulates the strip between two concentric rings by walking both in angle order and always
// advancing the ring whose next vertex comes first.
void ZipRings(const Ring& outer, const Ring& inner, std::vector<Triangle>& triangles) {
  const std::size_t p = outer.size(), q = inner.size();
  auto outer_angle = [&](std::size_t k) { return outer.angles[k % p] + kTwoPi * (k / p); };
  // Start the inner ring at the vertex closest in angle to the outer ring's first vertex, and
  // unwrap its angles to follow on from there.
  std::size_t start = 0;
  double best = kTwoPi;
  for (std::size_t l = 0; l < q; ++l) {
    const double gap = std::remainder(inner.angles[l] - outer.angles[0], kTwoPi);
    if (std::abs(gap) < best) best = std::abs(gap), start = l;
  }
  const double inner_base =
      outer.angles[0] + std::remainder(inner.angles[start] - outer.angles[0], kTwoPi);
  auto inner_angle = [&](std::size_t l) {
    if (l >= q) return inner_base + kTwoPi;
    const double step = inner.angles[(start + l) % q] - inner.angles[start];
    return inner_base + std::fmod(step + 2 * kTwoPi, kTwoPi);
  };
  auto outer_vertex = [&](std::size_t k) { return static_cast<VertexId>(outer.first + k % p); };
  auto inner_vertex = [&](std::size_t l) {
    return static_cast<VertexId>(inner.first + (start + l) % q);
  };
  std::size_t a = 0, b = 0;
  while (a < p || b < q) {
    const bool advance_outer = b == q || (a < p && outer_angle(a + 1) < inner_angle(b + 1));
    if (advance_outer) {
      triangles.push_back({outer_vertex(a), outer_vertex(a + 1), inner_vertex(b)});
      ++a;
    } else {
      triangles.push_back({outer_vertex(a), inner_vertex(b + 1), inner_vertex(b)});
      ++b;
    }
  }
}

// Minimises |A u - b|^2 by conjugate gradients on the normal equations (CGLS), starting from u.
// A is given by its rows (column index, weight). Returns the iterations taken, or Cancelled.
struct SparseRows {
  std::vector<std::size_t> offsets{0};
  std::vector<std::size_t> columns;
  std::vector<double> weights;
};

absl::StatusOr<std::size_t> SolveLeastSquares(const SparseRows& a, const std::vector<double>& b,
                                              std::vector<double>& u, double tolerance,
                                              std::size_t max_iterations,
                                              const ExecutionContext& execution) {
  const std::size_t rows = a.offsets.size() - 1, cols = u.size();
  auto multiply = [&](const std::vector<double>& x, std::vector<double>& y) {
    for (std::size_t r = 0; r < rows; ++r) {
      double sum = 0;
      for (std::size_t k = a.offsets[r]; k < a.offsets[r + 1]; ++k)
        sum += a.weights[k] * x[a.columns[k]];
      y[r] = sum;
    }
  };
  auto multiply_transposed = [&](const std::vector<double>& y, std::vector<double>& x) {
    std::fill(x.begin(), x.end(), 0.0);
    for (std::size_t r = 0; r < rows; ++r) {
      for (std::size_t k = a.offsets[r]; k < a.offsets[r + 1]; ++k)
        x[a.columns[k]] += a.weights[k] * y[r];
    }
  };
  auto dot = [](const std::vector<double>& x, const std::vector<double>& y) {
    double sum = 0;
    for (std::size_t i = 0; i < x.size(); ++i) sum += x[i] * y[i];
    return sum;
  };
  std::vector<double> residual(rows), gradient(cols), direction(cols), image(rows);
  multiply(u, residual);
  for (std::size_t r = 0; r < rows; ++r) residual[r] = b[r] - residual[r];
  multiply_transposed(residual, gradient);
  direction = gradient;
  double gamma = dot(gradient, gradient);
  const double stop = tolerance * tolerance * gamma;
  std::size_t iteration = 0;
  while (iteration < max_iterations && gamma > stop && gamma > 0) {
    // An iteration costs two passes over the rows: about 0.1 ms at the vertex budget.
    if (iteration % kCancelPollIterations == 0) {
      RETURN_IF_ERROR(execution.CheckNotCancelled("hole fill"));
    }
    ++iteration;
    multiply(direction, image);
    const double image_norm = dot(image, image);
    if (!(image_norm > 0)) break;
    const double alpha = gamma / image_norm;
    for (std::size_t i = 0; i < cols; ++i) u[i] += alpha * direction[i];
    for (std::size_t r = 0; r < rows; ++r) residual[r] -= alpha * image[r];
    multiply_transposed(residual, gradient);
    const double next_gamma = dot(gradient, gradient);
    const double beta = next_gamma / gamma;
    gamma = next_gamma;
    for (std::size_t i = 0; i < cols; ++i) direction[i] = gradient[i] + beta * direction[i];
  }
  return iteration;
}

// The exact minimiser of |A u - b|^2 for the three coordinates at once: A^T A is factored once
// (sparse Cholesky, LDL^T) and solved for each. Writes positions[first_unknown ..].
absl::Status SolveDirectly(const SparseRows& a, const std::vector<Vec3>& constant,
                           std::size_t first_unknown, std::vector<Vec3>& positions) {
  const std::size_t rows = a.offsets.size() - 1;
  const std::size_t unknowns = positions.size() - first_unknown;
  if (unknowns == 0) return absl::OkStatus();
  std::vector<Eigen::Triplet<double>> entries;
  entries.reserve(a.columns.size());
  for (std::size_t r = 0; r < rows; ++r) {
    for (std::size_t k = a.offsets[r]; k < a.offsets[r + 1]; ++k) {
      entries.emplace_back(static_cast<int>(r), static_cast<int>(a.columns[k]), a.weights[k]);
    }
  }
  Eigen::SparseMatrix<double> matrix(static_cast<int>(rows), static_cast<int>(unknowns));
  matrix.setFromTriplets(entries.begin(), entries.end());
  const Eigen::SparseMatrix<double> normal = matrix.transpose() * matrix;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(normal);
  if (solver.info() != Eigen::Success) {
    return absl::InvalidArgumentError("the fill's fairing system is singular");
  }
  Eigen::MatrixXd rhs(static_cast<Eigen::Index>(rows), 3);
  for (std::size_t r = 0; r < rows; ++r) {
    rhs(static_cast<Eigen::Index>(r), 0) = -constant[r].x;
    rhs(static_cast<Eigen::Index>(r), 1) = -constant[r].y;
    rhs(static_cast<Eigen::Index>(r), 2) = -constant[r].z;
  }
  const Eigen::MatrixXd solution = solver.solve(matrix.transpose() * rhs);
  if (solver.info() != Eigen::Success || !solution.allFinite()) {
    return absl::InvalidArgumentError("the fill's fairing solve failed");
  }
  for (std::size_t i = 0; i < unknowns; ++i) {
    const auto row = static_cast<Eigen::Index>(i);
    positions[first_unknown + i] = {solution(row, 0), solution(row, 1), solution(row, 2)};
  }
  return absl::OkStatus();
}

// The graph a fairing runs on: the fill's vertices (rim first, at their fill positions), then
// the surface's vertices around the rim that AddSurfaceRing adds, each node with its
// neighbours (repeats allowed).
struct FairingGraph {
  FairingGraph(const TriangleMesh& mesh, std::span<const std::uint8_t> absent_faces,
               const std::vector<VertexId>& rim, const HoleFill& fill)
      : mesh(mesh),
        absent_faces(absent_faces),
        neighbours(fill.positions.size()),
        positions(fill.positions),
        mesh_vertex_of_node(rim.begin(), rim.end()) {
    for (const Triangle& t : fill.triangles) {
      for (int k = 0; k < 3; ++k) {
        neighbours[t[k]].push_back(t[(k + 1) % 3]);
        neighbours[t[k]].push_back(t[(k + 2) % 3]);
      }
      triangles.push_back({t[0], t[1], t[2]});
    }
    mesh_vertex_of_node.resize(fill.positions.size(), kInvalidIndex);
    for (std::size_t i = 0; i < rim.size(); ++i) node_of_mesh_vertex.emplace(rim[i], i);
  }

  // Adds the surface neighbours of the nodes [begin, end) (rim or surface nodes) to their
  // neighbour lists, as new nodes where they are not nodes yet.
  void AddSurfaceRing(std::size_t begin, std::size_t end) {
    for (std::size_t node = begin; node < end; ++node) {
      const VertexId v = mesh_vertex_of_node[node];
      for (HalfedgeId corner : mesh.vertex_corners(v)) {
        const FaceId face = TriangleMesh::face_of(corner);
        if (!absent_faces.empty() && absent_faces[face] != 0) continue;
        std::array<std::size_t, 3> face_nodes{};
        int k = 0;
        for (VertexId u : mesh.triangle(face)) {
          auto [it, inserted] = node_of_mesh_vertex.emplace(u, positions.size());
          if (inserted) {
            positions.push_back(mesh.position(u));
            mesh_vertex_of_node.push_back(u);
            neighbours.emplace_back();
          }
          face_nodes[k++] = it->second;
          if (u != v) neighbours[node].push_back(it->second);
        }
        if (surface_faces.insert(face).second) triangles.push_back(face_nodes);
      }
    }
  }

  const TriangleMesh& mesh;
  std::span<const std::uint8_t> absent_faces;  // empty: none
  std::vector<std::vector<std::size_t>> neighbours;
  std::vector<Vec3> positions;
  std::vector<VertexId> mesh_vertex_of_node;  // kInvalidIndex for the fill's interior
  std::unordered_map<VertexId, std::size_t> node_of_mesh_vertex;
  // The fill's triangles and the surface's around the nodes AddSurfaceRing visited, in nodes.
  std::vector<std::array<std::size_t, 3>> triangles;
  std::unordered_set<FaceId> surface_faces;
};

// The Laplacian's weights at the nodes [0, rows): for each, its neighbours and their weights,
// summing to 1, so that (L x)_v = x_v - sum of weight * x_u.
std::vector<std::vector<std::pair<std::size_t, double>>> LaplacianWeights(FairingGraph& graph,
                                                                          std::size_t rows,
                                                                          FairingWeights kind) {
  std::vector<std::vector<std::pair<std::size_t, double>>> weights(rows);
  if (kind == FairingWeights::kUniform) {
    for (std::size_t v = 0; v < rows; ++v) {
      std::vector<std::size_t>& around = graph.neighbours[v];
      std::sort(around.begin(), around.end());
      around.erase(std::unique(around.begin(), around.end()), around.end());
      for (std::size_t u : around) {
        weights[v].push_back({u, 1.0 / static_cast<double>(around.size())});
      }
    }
    return weights;
  }
  // Each triangle adds half the cotangent of its angle at one corner to the opposite edge.
  std::vector<std::unordered_map<std::size_t, double>> edge_weight(rows);
  for (const std::array<std::size_t, 3>& t : graph.triangles) {
    for (int k = 0; k < 3; ++k) {
      const std::size_t a = t[(k + 1) % 3], b = t[(k + 2) % 3];
      const Vec3 pa = graph.positions[a] - graph.positions[t[k]];
      const Vec3 pb = graph.positions[b] - graph.positions[t[k]];
      const double sine = Norm(Cross(pa, pb));
      const double cotangent = sine > 0 ? Dot(pa, pb) / sine : 0;
      if (a < rows) edge_weight[a][b] += 0.5 * cotangent;
      if (b < rows) edge_weight[b][a] += 0.5 * cotangent;
    }
  }
  for (std::size_t v = 0; v < rows; ++v) {
    double total = 0;
    for (auto& [u, w] : edge_weight[v]) {
      // Obtuse pairs of angles give negative weights, which make the energy indefinite.
      w = std::max(w, kMinCotangentWeight);
      total += w;
    }
    for (const auto& [u, w] : edge_weight[v]) weights[v].push_back({u, w / total});
    std::sort(weights[v].begin(), weights[v].end());
  }
  return weights;
}

// Fairs the fill's interior so that L^3 x = 0 at every interior vertex, L the uniform graph
// Laplacian ((L x)_v = x_v - mean of v's neighbours) over the fill and the surface around it.
// L^3 at an interior vertex reaches three steps: through the rim into two rings of the surface,
// whose positions are held fixed, so the fill continues the surface's curvature. Solved
// directly (sparse LU: the system is not symmetric).
absl::Status FairCurvatureContinuous(const TriangleMesh& mesh,
                                     std::span<const std::uint8_t> absent_faces,
                                     const std::vector<VertexId>& rim, HoleFill& fill) {
  const std::size_t n = rim.size(), patch_size = fill.positions.size();
  if (patch_size == n) return absl::OkStatus();
  // Nodes: the patch (rim first), then the surface's first ring around the rim (the rim's
  // surface neighbours) and its second; L is needed at the interior, the rim and ring 1, never
  // at ring 2.
  FairingGraph graph(mesh, absent_faces, rim, fill);
  graph.AddSurfaceRing(0, n);
  const std::size_t ring1_end = graph.positions.size();
  graph.AddSurfaceRing(patch_size, ring1_end);
  std::vector<std::vector<std::size_t>>& neighbours = graph.neighbours;
  const std::vector<Vec3>& positions = graph.positions;
  const std::size_t nodes = positions.size();
  std::vector<Eigen::Triplet<double>> entries;
  for (std::size_t v = 0; v < ring1_end; ++v) {
    std::vector<std::size_t>& around = neighbours[v];
    std::sort(around.begin(), around.end());
    around.erase(std::unique(around.begin(), around.end()), around.end());
    if (around.empty()) continue;
    entries.emplace_back(static_cast<int>(v), static_cast<int>(v), 1.0);
    const double w = -1.0 / static_cast<double>(around.size());
    for (std::size_t u : around) entries.emplace_back(static_cast<int>(v), static_cast<int>(u), w);
  }
  Eigen::SparseMatrix<double, Eigen::RowMajor> laplacian(static_cast<int>(nodes),
                                                         static_cast<int>(nodes));
  laplacian.setFromTriplets(entries.begin(), entries.end());
  const Eigen::SparseMatrix<double, Eigen::RowMajor> interior_rows =
      laplacian.middleRows(static_cast<int>(n), static_cast<int>(patch_size - n));
  const Eigen::SparseMatrix<double, Eigen::RowMajor> cubed =
      Eigen::SparseMatrix<double, Eigen::RowMajor>(interior_rows * laplacian) * laplacian;
  // Split the columns: interior unknowns against fixed nodes (the rim and the two rings).
  const std::size_t unknowns = patch_size - n;
  std::vector<Eigen::Triplet<double>> system_entries;
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(unknowns), 3);
  for (int r = 0; r < cubed.outerSize(); ++r) {
    for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator it(cubed, r); it; ++it) {
      const std::size_t column = static_cast<std::size_t>(it.col());
      if (column >= n && column < patch_size) {
        system_entries.emplace_back(r, static_cast<int>(column - n), it.value());
      } else {
        rhs(r, 0) -= it.value() * positions[column].x;
        rhs(r, 1) -= it.value() * positions[column].y;
        rhs(r, 2) -= it.value() * positions[column].z;
      }
    }
  }
  Eigen::SparseMatrix<double> system(static_cast<int>(unknowns), static_cast<int>(unknowns));
  system.setFromTriplets(system_entries.begin(), system_entries.end());
  Eigen::SparseLU<Eigen::SparseMatrix<double>> solver;
  solver.analyzePattern(system);
  solver.factorize(system);
  if (solver.info() != Eigen::Success) {
    return absl::InvalidArgumentError("the fill's fairing system is singular");
  }
  const Eigen::MatrixXd solution = solver.solve(rhs);
  if (solver.info() != Eigen::Success || !solution.allFinite()) {
    return absl::InvalidArgumentError("the fill's fairing solve failed");
  }
  for (std::size_t i = 0; i < unknowns; ++i) {
    const auto row = static_cast<Eigen::Index>(i);
    fill.positions[n + i] = {solution(row, 0), solution(row, 1), solution(row, 2)};
  }
  return absl::OkStatus();
}

struct RingPlan {
  double radius;      // in the disk, in mesh units from the centre
  std::size_t count;  // vertices on the ring
};

// The rings inside a rim of `rim_count` vertices: each one spacing inside the last, the spacing
// starting at the rim's and multiplied by `growth` per ring, until the next ring would sit
// within half a spacing of the centre or have fewer than kMinRingVertices.
std::vector<RingPlan> PlanRings(double disk_radius, double rim_spacing, std::size_t rim_count,
                                double growth) {
  std::vector<RingPlan> plan;
  double spacing = rim_spacing, radius = disk_radius;
  std::size_t previous = rim_count;
  while (true) {
    radius -= spacing;
    const std::size_t count = std::min(
        previous, static_cast<std::size_t>(std::lround(kTwoPi * std::max(radius, 0.0) / spacing)));
    if (radius < 0.5 * spacing || count < kMinRingVertices) break;
    plan.push_back({radius, count});
    previous = count;
    spacing *= growth;
  }
  return plan;
}

std::size_t PlannedVertices(const std::vector<RingPlan>& plan, std::size_t rim_count) {
  std::size_t total = rim_count + 1;  // the rim and the centre
  for (const RingPlan& ring : plan) total += ring.count;
  return total;
}

// The rim's best-fit plane: through its centroid, normal to Newell's normal of the loop, with
// the loop turning counter-clockwise in the (u, v) frame.
struct RimPlane {
  Vec3 origin, u, v;
  Point2 Project(const Vec3& p) const { return {Dot(p - origin, u), Dot(p - origin, v)}; }
};

// The rim's centroid, and Newell's normal of the loop about it (twice its projected area long).
struct RimNormal {
  Vec3 origin, normal;
};

RimNormal NewellNormal(const TriangleMesh& mesh, const std::vector<VertexId>& rim) {
  const std::size_t n = rim.size();
  RimNormal result;
  for (VertexId r : rim) {
    result.origin = result.origin + (1.0 / static_cast<double>(n)) * mesh.position(r);
  }
  for (std::size_t i = 0; i < n; ++i) {
    result.normal = result.normal + Cross(mesh.position(rim[i]) - result.origin,
                                          mesh.position(rim[(i + 1) % n]) - result.origin);
  }
  return result;
}

std::optional<RimPlane> BestFitPlane(const TriangleMesh& mesh, const std::vector<VertexId>& rim) {
  const auto [origin, newell] = NewellNormal(mesh, rim);
  const double length = Norm(newell);
  if (!(length > 0)) return std::nullopt;
  const Vec3 normal = (1 / length) * newell;
  // Any unit vector in the plane, then the one a quarter turn from it.
  const Vec3 axis = std::abs(normal.x) < 0.9 ? Vec3{1, 0, 0} : Vec3{0, 1, 0};
  Vec3 u = Cross(axis, normal);
  u = (1 / Norm(u)) * u;
  return RimPlane{origin, u, Cross(normal, u)};
}

// The rim triangulated in its plane at `spacing` (FillLayout::kPlanar), its inner points placed
// on the plane (the fairing moves them); nullopt when the rim does not project to a simple
// polygon, leaves only degenerate ears, or needs more points than the budget. The only error is
// Cancelled.
absl::StatusOr<std::optional<HoleFill>> PlanarLayout(const TriangleMesh& mesh,
                                                     const std::vector<VertexId>& rim,
                                                     const RimPlane& plane, double spacing,
                                                     std::size_t max_vertices,
                                                     const ExecutionContext& execution) {
  const std::size_t n = rim.size();
  std::vector<Point2> polygon;
  polygon.reserve(n);
  for (VertexId r : rim) polygon.push_back(plane.Project(mesh.position(r)));
  absl::StatusOr<std::vector<Triangle>> ears = TriangulateSimplePolygon(polygon, execution);
  if (absl::IsCancelled(ears.status())) return ears.status();
  if (!ears.ok()) return std::nullopt;
  PolygonRefinementOptions refinement;
  refinement.max_points = std::max(max_vertices, 4 * n);
  refinement.execution = execution;
  // Two rim vertices the surface joins by an edge (across a corner of the rim) must not be
  // joined by the fill's too: that edge would have three faces.
  refinement.keep_apart = [&](VertexId i, VertexId j) {
    for (HalfedgeId corner : mesh.vertex_corners(rim[i])) {
      const Triangle& t = mesh.triangle(TriangleMesh::face_of(corner));
      if (t[0] == rim[j] || t[1] == rim[j] || t[2] == rim[j]) return true;
    }
    return false;
  };
  const std::vector<double> spacings(n, spacing);
  absl::StatusOr<PlanarTriangulation> refined =
      RefinePolygonTriangulation(polygon, *std::move(ears), spacings, refinement);
  if (absl::IsCancelled(refined.status())) return refined.status();
  if (!refined.ok()) return std::nullopt;
  HoleFill fill;
  for (VertexId r : rim) fill.positions.push_back(mesh.position(r));
  for (std::size_t i = n; i < refined->points.size(); ++i) {
    const Point2& p = refined->points[i];
    fill.positions.push_back(plane.origin + (p.x * plane.u + p.y * plane.v));
  }
  fill.triangles = std::move(refined->triangles);
  return fill;
}

double Component(const Vec3& v, int axis) { return axis == 0 ? v.x : axis == 1 ? v.y : v.z; }
void SetComponent(Vec3& v, int axis, double value) {
  (axis == 0 ? v.x : axis == 1 ? v.y : v.z) = value;
}

}  // namespace

absl::StatusOr<HoleFill> FillHole(const TriangleMesh& mesh, const BoundaryLoop& loop,
                                  const HoleFillOptions& options) {
  const FillShapeOptions& shape = options.shape;
  if (options.continuity != 1 && options.continuity != 2) {
    return absl::InvalidArgumentError(
        absl::StrFormat("fill continuity must be 1 or 2, got %d", options.continuity));
  }
  if (!(shape.spacing_scale > 0 && std::isfinite(shape.spacing_scale))) {
    return absl::InvalidArgumentError(
        absl::StrFormat("the fill's spacing scale must be positive, got %g", shape.spacing_scale));
  }
  if (shape.weights == FairingWeights::kCotangent && !options.direct_solve) {
    return absl::InvalidArgumentError("a fill faired with cotangent weights is solved directly");
  }
  if (options.continuity == 2 && shape.weights != FairingWeights::kUniform) {
    return absl::InvalidArgumentError(
        "a curvature-continuous fill (continuity 2) is faired with uniform weights");
  }
  if (options.continuity == 2 && !options.direct_solve) {
    return absl::InvalidArgumentError(
        "a curvature-continuous fill (continuity 2) is solved directly");
  }
  if (!options.absent_faces.empty() && options.absent_faces.size() != mesh.num_faces()) {
    return absl::InvalidArgumentError(absl::StrFormat("%d absent-face flags for a mesh of %d faces",
                                                      options.absent_faces.size(),
                                                      mesh.num_faces()));
  }
  const std::vector<VertexId>& rim = loop.vertices;
  const std::size_t n = rim.size();
  if (n < 3) {
    return absl::InvalidArgumentError(
        absl::StrFormat("a hole needs at least 3 rim vertices, got %d", n));
  }
  // The rim's angles around the disk are proportional to arc length.
  std::vector<double> arc(n + 1, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    arc[i + 1] = arc[i] + Distance(mesh.position(rim[i]), mesh.position(rim[(i + 1) % n]));
  }
  const double perimeter = arc[n];
  if (!(perimeter > 0)) return absl::InvalidArgumentError("the hole's rim has zero perimeter");

  HoleFill fill;
  Ring rim_ring;
  for (std::size_t i = 0; i < n; ++i) {
    rim_ring.angles.push_back(kTwoPi * arc[i] / perimeter);
    fill.positions.push_back(mesh.position(rim[i]));
  }
  Vec3 centroid;
  for (std::size_t i = 0; i < n; ++i) {
    const double weight = (arc[i + 1] - arc[i]) / perimeter;
    centroid =
        centroid + (0.5 * weight) * (mesh.position(rim[i]) + mesh.position(rim[(i + 1) % n]));
  }
  // The rim point at a disk angle, interpolated along the rim by arc length.
  auto rim_point = [&](double angle) {
    const double s = std::fmod(std::fmod(angle, kTwoPi) + kTwoPi, kTwoPi) / kTwoPi * perimeter;
    const std::size_t i = std::min<std::size_t>(
        n - 1,
        static_cast<std::size_t>(std::upper_bound(arc.begin(), arc.end(), s) - arc.begin()) - 1);
    const double length = arc[i + 1] - arc[i];
    const double t = length > 0 ? (s - arc[i]) / length : 0;
    return (1 - t) * mesh.position(rim[i]) + t * mesh.position(rim[(i + 1) % n]);
  };

  // Rings inward: ring k sits one spacing inside ring k - 1, with as many vertices as that
  // spacing fits on its circumference.
  const double disk_radius = perimeter / kTwoPi;
  double rim_spacing = perimeter / static_cast<double>(n);
  // The same spacing in space, for a layout in the rim's plane (FillLayout::kPlanar).
  double planar_spacing = rim_spacing;
  if (shape.spacing == FillSpacing::kSurroundingEdges) {
    // The layout is the rim scaled towards its centroid, so a step of s along the disk's radius
    // is s * (the rim's mean distance from the centroid) / disk_radius in space: the step that
    // gives the surface's edge length there.
    double rim_radius = 0, edge_sum = 0;
    std::size_t edge_count = 0;
    for (std::size_t i = 0; i < n; ++i) {
      rim_radius +=
          (arc[i + 1] - arc[i]) / perimeter *
          Distance(0.5 * (mesh.position(rim[i]) + mesh.position(rim[(i + 1) % n])), centroid);
      for (HalfedgeId corner : mesh.vertex_corners(rim[i])) {
        for (VertexId u : mesh.triangle(TriangleMesh::face_of(corner))) {
          if (u == rim[i]) continue;
          edge_sum += Distance(mesh.position(u), mesh.position(rim[i]));
          ++edge_count;
        }
      }
    }
    if (rim_radius > 0 && edge_count > 0) {
      planar_spacing = edge_sum / static_cast<double>(edge_count);
      rim_spacing = planar_spacing * disk_radius / rim_radius;
    }
  }
  rim_spacing *= shape.spacing_scale;
  planar_spacing *= shape.spacing_scale;
  if (options.layout == FillLayout::kPlanar) {
    const std::optional<RimPlane> plane = BestFitPlane(mesh, rim);
    std::optional<HoleFill> planar;
    if (plane.has_value()) {
      ASSIGN_OR_RETURN(planar, PlanarLayout(mesh, rim, *plane, planar_spacing, options.max_vertices,
                                            options.execution));
    }
    if (!planar.has_value()) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "the rim does not project to a simple polygon in its best-fit plane, or its "
          "triangulation there needs more than %d points",
          std::max(options.max_vertices, 4 * n)));
    }
    fill = *std::move(planar);
  } else {
    double growth = 1;
    std::vector<RingPlan> plan = PlanRings(disk_radius, rim_spacing, n, growth);
    while (PlannedVertices(plan, n) > options.max_vertices && growth < kMaxRingGrowth) {
      growth *= kRingGrowthStep;
      plan = PlanRings(disk_radius, rim_spacing, n, growth);
    }
    std::vector<Ring> rings{rim_ring};
    for (const RingPlan& planned : plan) {
      Ring ring;
      ring.first = fill.positions.size();
      const double offset =
          (rings.size() % 2) * std::numbers::pi / static_cast<double>(planned.count);
      for (std::size_t j = 0; j < planned.count; ++j) {
        const double angle =
            offset + kTwoPi * static_cast<double>(j) / static_cast<double>(planned.count);
        ring.angles.push_back(angle);
        fill.positions.push_back(centroid +
                                 (planned.radius / disk_radius) * (rim_point(angle) - centroid));
      }
      ZipRings(rings.back(), ring, fill.triangles);
      rings.push_back(std::move(ring));
    }
    const VertexId centre = static_cast<VertexId>(fill.positions.size());
    fill.positions.push_back(centroid);
    const Ring& last = rings.back();
    for (std::size_t j = 0; j < last.size(); ++j) {
      fill.triangles.push_back({static_cast<VertexId>(last.first + j),
                                static_cast<VertexId>(last.first + (j + 1) % last.size()), centre});
    }
  }

  if (options.continuity == 2) {
    RETURN_IF_ERROR(FairCurvatureContinuous(mesh, options.absent_faces, rim, fill));
    return fill;
  }
  // Fairing. Nodes: the patch's vertices, then the mesh vertices around the rim (fixed).
  const std::size_t patch_size = fill.positions.size();
  FairingGraph graph(mesh, options.absent_faces, rim, fill);
  graph.AddSurfaceRing(0, n);
  // Rows: the Laplacian of every patch vertex (rim included); columns: interior vertices.
  SparseRows rows;
  std::vector<Vec3> constant;  // the fixed nodes' part of each row
  auto build_rows = [&] {
    rows = SparseRows{};
    constant.clear();
    const auto weights = LaplacianWeights(graph, patch_size, shape.weights);
    for (std::size_t v = 0; v < patch_size; ++v) {
      Vec3 fixed;
      auto add = [&](std::size_t node, double weight) {
        if (node >= n && node < patch_size) {
          rows.columns.push_back(node - n);
          rows.weights.push_back(weight);
        } else {
          fixed = fixed + weight * graph.positions[node];
        }
      };
      add(v, 1.0);
      for (const auto& [u, w] : weights[v]) add(u, -w);
      rows.offsets.push_back(rows.columns.size());
      constant.push_back(fixed);
    }
  };
  const std::size_t unknowns = patch_size - n;
  if (options.direct_solve) {
    // Cotangent weights depend on the shape they fair: taken from the initial layout first, then
    // from the faired fill.
    const int passes = shape.weights == FairingWeights::kCotangent ? 2 : 1;
    for (int pass = 0; pass < passes; ++pass) {
      build_rows();
      RETURN_IF_ERROR(SolveDirectly(rows, constant, n, fill.positions));
      std::copy(fill.positions.begin() + n, fill.positions.end(), graph.positions.begin() + n);
    }
    return fill;
  }
  build_rows();
  std::vector<double> rhs(patch_size), u(unknowns);
  for (int axis = 0; axis < 3; ++axis) {
    for (std::size_t r = 0; r < patch_size; ++r) rhs[r] = -Component(constant[r], axis);
    for (std::size_t i = 0; i < unknowns; ++i) u[i] = Component(fill.positions[n + i], axis);
    ASSIGN_OR_RETURN(const std::size_t iterations,
                     SolveLeastSquares(rows, rhs, u, options.fairing_tolerance,
                                       options.max_fairing_iterations, options.execution));
    fill.fairing_iterations += iterations;
    for (std::size_t i = 0; i < unknowns; ++i) SetComponent(fill.positions[n + i], axis, u[i]);
  }
  return fill;
}

absl::StatusOr<std::vector<double>> FillDistancesFrom(const TriangleMesh& mesh,
                                                      const BoundaryLoop& loop,
                                                      std::span<const std::size_t> from,
                                                      const HoleFillOptions& options) {
  ASSIGN_OR_RETURN(HoleFill fill, FillHole(mesh, loop, options));
  absl::StatusOr<TriangleMesh> patch =
      TriangleMesh::Create(std::move(fill.positions), std::move(fill.triangles));
  if (!patch.ok()) {
    return absl::InvalidArgumentError(
        absl::StrCat("the faired fill is degenerate: ", patch.status().message()));
  }
  const std::size_t n = loop.vertices.size();
  std::vector<double> rows(from.size() * n);
  const FastMarchingSolver solver(*patch);
  FastMarchingOptions march;
  march.execution = options.execution;
  for (std::size_t k : from) {
    if (k >= n) return absl::InvalidArgumentError("loop position out of range");
  }
  // Each march writes its own row.
  RETURN_IF_ERROR(ParallelFor(from.size(), options.execution.threads, [&](std::size_t k) {
    RETURN_IF_ERROR(options.execution.CheckNotCancelled("hole fill"));
    const SurfacePoint source = SurfacePoint::AtVertex(static_cast<VertexId>(from[k]));
    ASSIGN_OR_RETURN(const DistanceField field, solver.Compute({&source, 1}, march));
    std::copy(field.distance.begin(), field.distance.begin() + n, rows.begin() + k * n);
    return absl::OkStatus();
  }));
  return rows;
}

absl::StatusOr<std::vector<double>> FillCrossingDistances(const TriangleMesh& mesh,
                                                          const BoundaryLoop& loop,
                                                          const HoleFillOptions& options) {
  const std::size_t n = loop.vertices.size();
  std::vector<std::size_t> every(n);
  for (std::size_t i = 0; i < n; ++i) every[i] = i;
  ASSIGN_OR_RETURN(std::vector<double> table, FillDistancesFrom(mesh, loop, every, options));
  // The shorter of the two directions (fast marching errs long). The mean of the two, which is
  // what the calibration's one-direction rows estimate, measured slightly worse: setting B
  // median E_hole ratio 0.263 against 0.255 (docs/algorithm.md).
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      const double d = std::min(table[i * n + j], table[j * n + i]);
      table[i * n + j] = table[j * n + i] = d;
    }
  }
  return table;
}

double ProjectedRimArea(const TriangleMesh& mesh, const BoundaryLoop& loop) {
  if (loop.vertices.size() < 3) return 0;
  return 0.5 * Norm(NewellNormal(mesh, loop.vertices).normal);
}

}  // namespace geodesic
