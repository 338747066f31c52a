// Plain fast marching: known answers on analytic meshes and the real bunny, error handling.
#include "core/fast_marching.h"

#include <cmath>
#include <fstream>
#include <sstream>

#include "core/error_metrics.h"
#include "core/mesh_io.h"
#include "gtest/gtest.h"
#include "tests/analytic_meshes.h"

namespace geodesic {
namespace {

using analytic::GridVertex;
using analytic::MakeGrid;
using analytic::MakeIcosphere;

std::vector<double> EuclideanFrom(const TriangleMesh& mesh, const Vec3& source) {
  std::vector<double> d(mesh.num_vertices());
  for (VertexId v = 0; v < mesh.num_vertices(); ++v) d[v] = Distance(mesh.position(v), source);
  return d;
}

std::vector<double> GreatCircleFrom(const TriangleMesh& mesh, VertexId source) {
  std::vector<double> d(mesh.num_vertices());
  const Vec3 s = mesh.position(source);
  for (VertexId v = 0; v < mesh.num_vertices(); ++v) {
    d[v] = std::acos(std::clamp(Dot(mesh.position(v), s), -1.0, 1.0));
  }
  return d;
}

double MaxAbsDifference(std::span<const double> a, std::span<const double> b) {
  double worst = 0;
  for (std::size_t i = 0; i < a.size(); ++i) worst = std::max(worst, std::abs(a[i] - b[i]));
  return worst;
}

DistanceField Solve(const TriangleMesh& mesh, std::vector<SurfacePoint> sources,
                    FastMarchingOptions options = {}) {
  absl::StatusOr<DistanceField> field = ComputeFastMarching(mesh, sources, options);
  EXPECT_TRUE(field.ok()) << field.status();
  return field.ok() ? *std::move(field) : DistanceField{};
}

TEST(FastMarchingTest, VirtualSourceIsExactOnAFlatGrid) {
  // On a plane every unfolding is exact, so the virtual-source update reproduces Euclidean
  // distance up to round-off (the planar update does not: it is first order).
  const TriangleMesh grid = MakeGrid(40, 40, 1.0);
  const VertexId source = GridVertex(40, 13, 21);
  const DistanceField field = Solve(grid, {SurfacePoint::AtVertex(source)});
  EXPECT_LT(MaxAbsDifference(field.distance, EuclideanFrom(grid, grid.position(source))), 1e-12);
  EXPECT_EQ(field.distance[source], 0.0);
  EXPECT_EQ(field.unreached_count, 0u);
}

TEST(FastMarchingTest, PlanarUpdateIsFirstOrderOnAFlatGrid) {
  const TriangleMesh grid = MakeGrid(40, 40, 1.0);
  const VertexId source = GridVertex(40, 13, 21);
  FastMarchingOptions planar;
  planar.update_rule = UpdateRule::kPlanar;
  const DistanceField field = Solve(grid, {SurfacePoint::AtVertex(source)}, planar);
  const RelativeError error =
      MeanRelativeError(field.distance, EuclideanFrom(grid, grid.position(source)));
  EXPECT_GT(error.mean, 1e-3);  // measurably wrong ...
  EXPECT_LT(error.mean, 3e-2);  // ... but still a distance
}

TEST(FastMarchingTest, FacePointSourceOnAFlatGrid) {
  const TriangleMesh grid = MakeGrid(30, 30, 1.0);
  const SurfacePoint source = SurfacePoint::InFace(417, {0.2, 0.3, 0.5});
  const DistanceField field = Solve(grid, {source});
  const std::vector<double> truth = EuclideanFrom(grid, PositionOf(grid, source));
  // The face's corners are exact. Beyond them, right-angled corners close to the source can be
  // reached before their upwind neighbour (a near-field effect of a point inside a face), which
  // costs at most a few percent of an edge length there and far less further out.
  for (VertexId v : grid.triangle(417)) EXPECT_NEAR(field.distance[v], truth[v], 1e-15);
  EXPECT_LT(MaxAbsDifference(field.distance, truth), 0.05 / 30);
  EXPECT_LT(MeanRelativeError(field.distance, truth).mean, 1e-3);
}

TEST(FastMarchingTest, SeveralSourcesGiveTheNearest) {
  const TriangleMesh grid = MakeGrid(30, 30, 1.0);
  const VertexId a = GridVertex(30, 3, 4), b = GridVertex(30, 25, 20);
  const DistanceField field = Solve(grid, {SurfacePoint::AtVertex(a), SurfacePoint::AtVertex(b)});
  const std::vector<double> da = EuclideanFrom(grid, grid.position(a));
  const std::vector<double> db = EuclideanFrom(grid, grid.position(b));
  std::vector<double> nearest(da.size());
  for (std::size_t i = 0; i < da.size(); ++i) nearest[i] = std::min(da[i], db[i]);
  // Exact except along the bisector, where the two wavefronts meet inside a triangle.
  EXPECT_LT(MeanRelativeError(field.distance, nearest).mean, 1e-3);
  EXPECT_EQ(field.distance[a], 0.0);
  EXPECT_EQ(field.distance[b], 0.0);
}

TEST(FastMarchingTest, SphereMatchesGreatCircleDistance) {
  const TriangleMesh sphere = MakeIcosphere(5);  // 10242 vertices
  const VertexId source = 7;
  const std::vector<double> truth = GreatCircleFrom(sphere, source);
  const DistanceField virtual_source = Solve(sphere, {SurfacePoint::AtVertex(source)});
  FastMarchingOptions planar_options;
  planar_options.update_rule = UpdateRule::kPlanar;
  const DistanceField planar = Solve(sphere, {SurfacePoint::AtVertex(source)}, planar_options);
  const double e_virtual = MeanRelativeError(virtual_source.distance, truth).mean;
  const double e_planar = MeanRelativeError(planar.distance, truth).mean;
  // The polyhedral sphere is slightly shorter than the smooth one, so the error cannot vanish;
  // measured 0.094 % (virtual source) and 0.76 % (planar).
  EXPECT_LT(e_virtual, 0.0015);
  EXPECT_GT(e_planar, 3 * e_virtual);
}

TEST(FastMarchingTest, BunnyMatchesExactPolyhedralDistance) {
  // data/bunny.ref holds exact polyhedral distances (MMP) from vertex 9632 (1-based).
  absl::StatusOr<TriangleMesh> bunny = LoadMesh(GEODESIC_DATA_DIR "/bunny.obj");
  ASSERT_TRUE(bunny.ok()) << bunny.status();
  std::ifstream ref(GEODESIC_DATA_DIR "/bunny.ref");
  std::string line;
  std::getline(ref, line);  // "2 14290"
  std::getline(ref, line);  // column names
  std::vector<double> exact;
  double e, f;
  while (ref >> e >> f) exact.push_back(e);
  ASSERT_EQ(exact.size(), bunny->num_vertices());
  const VertexId source = 9631;
  ASSERT_EQ(exact[source], 0.0);

  const DistanceField field = Solve(*bunny, {SurfacePoint::AtVertex(source)});
  const double error = MeanRelativeError(field.distance, exact).mean;
  EXPECT_LT(error, 0.004);  // the engine's accuracy target on the bunny: E_exact <= 0.4 %

  FastMarchingOptions planar_options;
  planar_options.update_rule = UpdateRule::kPlanar;
  const DistanceField planar = Solve(*bunny, {SurfacePoint::AtVertex(source)}, planar_options);
  EXPECT_GT(MeanRelativeError(planar.distance, exact).mean, 3 * error);
}

TEST(FastMarchingTest, NeverBelowTheStraightLineDistance) {
  // Max Planck is half obtuse slivers, where unfolded stencils can undershoot the chord; the
  // field is clamped at acceptance so no value is below it.
  absl::StatusOr<TriangleMesh> mesh = LoadMesh(GEODESIC_DATA_DIR "/max_planck.obj");
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  const FastMarchingSolver solver(*mesh);
  for (VertexId source = 0; source < mesh->num_vertices(); source += 263) {
    const SurfacePoint s = SurfacePoint::AtVertex(source);
    absl::StatusOr<DistanceField> field = solver.Compute({&s, 1});
    ASSERT_TRUE(field.ok());
    for (VertexId v = 0; v < mesh->num_vertices(); ++v) {
      ASSERT_GE(field->distance[v], Distance(mesh->position(v), mesh->position(source)))
          << "source " << source << ", vertex " << v;
    }
  }
}

TEST(FastMarchingTest, UnreachableVerticesAreInfinite) {
  // Two separate grids in one mesh, plus an isolated vertex.
  const TriangleMesh a = MakeGrid(5, 5, 1.0);
  std::vector<Vec3> positions(a.positions().begin(), a.positions().end());
  std::vector<Triangle> triangles(a.triangles().begin(), a.triangles().end());
  const VertexId offset = static_cast<VertexId>(positions.size());
  for (const Vec3& p : a.positions()) positions.push_back(p + Vec3{5, 0, 0});
  for (Triangle t : a.triangles())
    triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
  positions.push_back({-3, -3, -3});
  absl::StatusOr<TriangleMesh> mesh = TriangleMesh::Create(positions, triangles);
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  const DistanceField field = Solve(*mesh, {SurfacePoint::AtVertex(0)});
  EXPECT_EQ(field.unreached_count, a.num_vertices() + 1);
  for (VertexId v = 0; v < mesh->num_vertices(); ++v) {
    if (v < offset) {
      EXPECT_TRUE(std::isfinite(field.distance[v]));
    } else {
      EXPECT_EQ(field.distance[v], kInfinity) << v;
    }
  }
}

TEST(FastMarchingTest, MaxDistanceStopsEarlyWithoutChangingNearValues) {
  const TriangleMesh sphere = MakeIcosphere(4);
  const DistanceField full = Solve(sphere, {SurfacePoint::AtVertex(0)});
  FastMarchingOptions limited;
  limited.max_distance = 1.0;
  const DistanceField near = Solve(sphere, {SurfacePoint::AtVertex(0)}, limited);
  std::size_t beyond = 0;
  for (VertexId v = 0; v < sphere.num_vertices(); ++v) {
    if (full.distance[v] <= 1.0) {
      EXPECT_EQ(near.distance[v], full.distance[v]);
    } else {
      EXPECT_EQ(near.distance[v], kInfinity);
      ++beyond;
    }
  }
  EXPECT_GT(beyond, 0u);
  EXPECT_EQ(near.unreached_count, beyond);
}

TEST(FastMarchingTest, StopsOnceTheAwaitedVerticesAreAcceptedWithTheirFullRunValues) {
  const TriangleMesh sphere = MakeIcosphere(4);
  const DistanceField full = Solve(sphere, {SurfacePoint::AtVertex(0)});
  // Two vertices about a third of the way round, and one of them twice.
  std::vector<VertexId> awaited;
  for (VertexId v = 0; v < sphere.num_vertices() && awaited.size() < 2; ++v) {
    if (std::abs(full.distance[v] - 1.0) < 0.05) awaited.push_back(v);
  }
  ASSERT_EQ(awaited.size(), 2u);
  awaited.push_back(awaited[0]);
  FastMarchingOptions options;
  options.stop_when_accepted = awaited;
  const DistanceField partial = Solve(sphere, {SurfacePoint::AtVertex(0)}, options);
  for (VertexId v : awaited) EXPECT_EQ(partial.distance[v], full.distance[v]);
  // Whatever was reached is exact; the far side was never marched.
  std::size_t reached = 0;
  for (VertexId v = 0; v < sphere.num_vertices(); ++v) {
    if (std::isinf(partial.distance[v])) continue;
    EXPECT_EQ(partial.distance[v], full.distance[v]) << v;
    EXPECT_LE(partial.distance[v], 1.05) << v;
    ++reached;
  }
  EXPECT_LT(reached, sphere.num_vertices() / 2);
  EXPECT_EQ(partial.unreached_count, sphere.num_vertices() - reached);

  // Beyond max_distance an awaited vertex stays +inf, as without the stop.
  options.max_distance = 0.5;
  const DistanceField capped = Solve(sphere, {SurfacePoint::AtVertex(0)}, options);
  EXPECT_EQ(capped.distance[awaited[0]], kInfinity);
}

TEST(FastMarchingTest, ObtuseCornersAreUnfolded) {
  // A flat grid sheared so that every cell has an obtuse corner (about 124 degrees). With the
  // corners unfolded the field stays exact; the direct obtuse update restarts the wave at
  // vertices and errs by about 2 %.
  TriangleMesh base = MakeGrid(30, 30, 1.0);
  std::vector<Vec3> positions(base.positions().begin(), base.positions().end());
  for (Vec3& p : positions) p = {p.x + 0.6 * p.y, 0.5 * p.y, 0};
  absl::StatusOr<TriangleMesh> sheared = TriangleMesh::Create(
      positions, std::vector<Triangle>(base.triangles().begin(), base.triangles().end()));
  ASSERT_TRUE(sheared.ok());
  const FastMarchingSolver solver(*sheared);
  EXPECT_EQ(solver.stencils().num_obtuse_corners(), sheared->num_faces() / 2);
  EXPECT_EQ(solver.stencils().num_split_corners(), solver.stencils().num_obtuse_corners());
  const VertexId source = GridVertex(30, 15, 15);
  const SurfacePoint s = SurfacePoint::AtVertex(source);
  const std::vector<double> truth = EuclideanFrom(*sheared, sheared->position(source));
  absl::StatusOr<DistanceField> unfolded = solver.Compute({&s, 1});
  FastMarchingOptions direct_options;
  direct_options.unfold_obtuse_corners = false;
  absl::StatusOr<DistanceField> direct = solver.Compute({&s, 1}, direct_options);
  ASSERT_TRUE(unfolded.ok() && direct.ok());
  EXPECT_LT(MaxAbsDifference(unfolded->distance, truth), 1e-12);
  EXPECT_GT(MeanRelativeError(direct->distance, truth).mean, 5e-3);
}

TEST(FastMarchingTest, ConfinedToARegionMarchesOnlyThere) {
  // The left half of a flat grid (x <= 20 of 0-40, a convex region): paths between its vertices
  // stay in it, so the confined march gives the full run's values there, and +inf outside.
  const int n = 40;
  const TriangleMesh grid = MakeGrid(n, n, 1.0);
  std::vector<std::uint8_t> left(grid.num_vertices(), 0);
  std::size_t outside = 0;
  for (int j = 0; j <= n; ++j) {
    for (int i = 0; i <= n; ++i) {
      left[GridVertex(n, i, j)] = i <= n / 2 ? 1 : 0;
      outside += i <= n / 2 ? 0 : 1;
    }
  }
  const VertexId source = GridVertex(n, 7, 13);
  const DistanceField full = Solve(grid, {SurfacePoint::AtVertex(source)});
  FastMarchingOptions options;
  options.confine_to = left;
  const DistanceField confined = Solve(grid, {SurfacePoint::AtVertex(source)}, options);
  ASSERT_EQ(confined.distance.size(), grid.num_vertices());
  for (VertexId v = 0; v < grid.num_vertices(); ++v) {
    if (left[v]) {
      EXPECT_NEAR(confined.distance[v], full.distance[v], 1e-12) << v;
    } else {
      EXPECT_TRUE(std::isinf(confined.distance[v])) << v;
    }
  }
  EXPECT_EQ(confined.unreached_count, outside);

  // A source outside the region keeps its own value; nothing else is reached from it unless
  // the region touches it.
  const VertexId right_source = GridVertex(n, n - 3, 5);
  const DistanceField from_outside = Solve(grid, {SurfacePoint::AtVertex(right_source)}, options);
  EXPECT_EQ(from_outside.distance[right_source], 0.0);
  EXPECT_EQ(from_outside.unreached_count, grid.num_vertices() - 1);

  // One entry per vertex, or InvalidArgument.
  const std::vector<std::uint8_t> short_mask(grid.num_vertices() - 1, 1);
  options.confine_to = short_mask;
  const SurfacePoint s = SurfacePoint::AtVertex(source);
  const absl::Status status = FastMarchingSolver(grid).Compute({&s, 1}, options).status();
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(status.message().find("confine_to"), std::string::npos) << status;
}

TEST(FastMarchingTest, RejectsBadInput) {
  const TriangleMesh grid = MakeGrid(4, 4, 1.0);
  const FastMarchingSolver solver(grid);
  EXPECT_EQ(solver.Compute({}).status().code(), absl::StatusCode::kInvalidArgument);
  const SurfacePoint out_of_range = SurfacePoint::AtVertex(1000);
  absl::Status status = solver.Compute({&out_of_range, 1}).status();
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(status.message().find("1000"), std::string::npos) << status;
  const SurfacePoint bad_face = SurfacePoint::InFace(3, {0.5, 0.6, 0.1});
  EXPECT_EQ(solver.Compute({&bad_face, 1}).status().code(), absl::StatusCode::kInvalidArgument);
  const SurfacePoint ok = SurfacePoint::AtVertex(0);
  const VertexId not_a_vertex = 1000;
  FastMarchingOptions stop_options;
  stop_options.stop_when_accepted = {&not_a_vertex, 1};
  status = solver.Compute({&ok, 1}, stop_options).status();
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(status.message().find("1000"), std::string::npos) << status;
  for (double bad : {std::nan(""), 0.0, -1.0}) {
    FastMarchingOptions options;
    options.max_distance = bad;
    EXPECT_EQ(solver.Compute({&ok, 1}, options).status().code(),
              absl::StatusCode::kInvalidArgument);
  }
}

TEST(FastMarchingTest, CancellationStopsTheMarch) {
  const TriangleMesh sphere = MakeIcosphere(5);
  int polls = 0;
  FastMarchingOptions options;
  options.execution.cancel = [&polls] { return ++polls >= 1; };
  const SurfacePoint source = SurfacePoint::AtVertex(0);
  EXPECT_EQ(ComputeFastMarching(sphere, {&source, 1}, options).status().code(),
            absl::StatusCode::kCancelled);
  EXPECT_EQ(polls, 1);
}

}  // namespace
}  // namespace geodesic
