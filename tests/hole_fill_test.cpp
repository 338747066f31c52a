// Faired hole filling and its calibration: the fill is a valid disk bounded by the rim, lies on
// the surface it replaces where that surface is known (plane, sphere), stays within its vertex
// budget, and the calibration beside the hole tells a smooth surface from a detailed one.
#include "core/hole_fill.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <numbers>
#include <optional>
#include <vector>

#include "core/boundary_analysis.h"
#include "core/fast_marching.h"
#include "core/fill_calibration.h"
#include "core/mesh_io.h"
#include "gtest/gtest.h"
#include "tests/analytic_meshes.h"

namespace geodesic {
namespace {

// A unit square grid of n x n cells with a round hole of radius `radius` at its centre; `height`
// displaces it out of the plane.
analytic::SubMesh GridWithRoundHole(int n, double radius,
                                    double (*height)(double x, double y) = nullptr) {
  TriangleMesh grid = analytic::MakeGrid(n, n, 1.0);
  if (height != nullptr) {
    std::vector<Vec3> positions(grid.positions().begin(), grid.positions().end());
    for (Vec3& p : positions) p.z = height(p.x, p.y);
    std::vector<Triangle> triangles(grid.triangles().begin(), grid.triangles().end());
    grid = *TriangleMesh::Create(std::move(positions), std::move(triangles));
  }
  absl::StatusOr<analytic::SubMesh> holed = analytic::RemoveFacesWhere(
      grid, [&](const Vec3& c) { return std::hypot(c.x - 0.5, c.y - 0.5) < radius; });
  EXPECT_TRUE(holed.ok()) << holed.status();
  return *std::move(holed);
}

// The loop of the hole: the shortest of the mesh's loops (the grid's border is longer).
BoundaryLoop HoleLoop(const TriangleMesh& mesh) {
  MeshAnalysis analysis = AnalyzeMesh(mesh);
  EXPECT_FALSE(analysis.boundary_loops.empty());
  return analysis.boundary_loops.back();  // longest perimeter first
}

TEST(HoleFillTest, FillIsADiskBoundedByTheRim) {
  const analytic::SubMesh holed = GridWithRoundHole(60, 0.2);
  const BoundaryLoop loop = HoleLoop(holed.mesh);
  absl::StatusOr<HoleFill> fill = FillHole(holed.mesh, loop);
  ASSERT_TRUE(fill.ok()) << fill.status();
  const std::size_t n = loop.vertices.size();
  ASSERT_GT(fill->positions.size(), n);
  for (std::size_t i = 0; i < n; ++i) {
    EXPECT_EQ(fill->positions[i], holed.mesh.position(loop.vertices[i])) << i;
  }
  absl::StatusOr<TriangleMesh> patch = TriangleMesh::Create(fill->positions, fill->triangles);
  ASSERT_TRUE(patch.ok()) << patch.status();
  const MeshAnalysis analysis = AnalyzeMesh(*patch);
  EXPECT_EQ(analysis.num_components, 1u);
  EXPECT_EQ(analysis.euler_characteristic, 1);  // a disk
  ASSERT_EQ(analysis.boundary_loops.size(), 1u);
  // Its one border is the rim: vertices 0 .. n-1, in loop order (either direction).
  std::vector<VertexId> border = analysis.boundary_loops[0].vertices;
  ASSERT_EQ(border.size(), n);
  std::rotate(border.begin(), std::find(border.begin(), border.end(), 0u), border.end());
  if (border[1] != 1) std::reverse(border.begin() + 1, border.end());
  for (std::size_t i = 0; i < n; ++i) EXPECT_EQ(border[i], i);
  // A hole in a plane is filled in the plane.
  for (const Vec3& p : fill->positions) EXPECT_EQ(p.z, 0.0);
}

TEST(HoleFillTest, CrossingDistancesInAPlaneAreStraightLines) {
  const analytic::SubMesh holed = GridWithRoundHole(80, 0.2);
  const BoundaryLoop loop = HoleLoop(holed.mesh);
  absl::StatusOr<std::vector<double>> table = FillCrossingDistances(holed.mesh, loop);
  ASSERT_TRUE(table.ok()) << table.status();
  const std::size_t n = loop.vertices.size();
  double sum = 0;
  std::size_t pairs = 0;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < n; ++j) {
      if (!AcrossTheLoop(i, j, n)) continue;
      const double straight =
          Distance(holed.mesh.position(loop.vertices[i]), holed.mesh.position(loop.vertices[j]));
      ASSERT_GE((*table)[i * n + j], straight * (1 - 1e-12));
      sum += (*table)[i * n + j] / straight - 1;
      ++pairs;
    }
  }
  EXPECT_LT(sum / pairs, 0.002);  // measured 0.031 % (fast marching's own error)
}

TEST(HoleFillTest, FillOfASphereCapStaysOnTheSphere) {
  const TriangleMesh sphere = analytic::MakeIcosphere(5);
  const Vec3 centre{0.0, 0.6, 0.8};
  absl::StatusOr<analytic::SubMesh> holed = analytic::RemoveFacesWhere(sphere, [&](const Vec3& c) {
    return std::acos(std::clamp(Dot(c, centre) / Norm(c), -1.0, 1.0)) < 0.5;
  });
  ASSERT_TRUE(holed.ok());
  const BoundaryLoop loop = HoleLoop(holed->mesh);
  absl::StatusOr<HoleFill> fill = FillHole(holed->mesh, loop);
  ASSERT_TRUE(fill.ok()) << fill.status();
  double worst = 0;
  for (const Vec3& p : fill->positions) worst = std::max(worst, std::abs(Norm(p) - 1));
  // The flat layout's cap would sag by 1 - cos(0.5) = 0.12 at its centre; the thin plate
  // continues the sphere's slope and curvature into the hole.
  EXPECT_LT(worst, 0.02);  // measured 1.24 %
}

// The largest distance of a fill vertex from the unit sphere, for a cap of angular radius 0.5
// filled with `shape` (solved directly, as the marched fills are).
double WorstSphereDeviation(const FillShapeOptions& shape) {
  const TriangleMesh sphere = analytic::MakeIcosphere(5);
  const Vec3 centre{0.0, 0.6, 0.8};
  absl::StatusOr<analytic::SubMesh> holed = analytic::RemoveFacesWhere(sphere, [&](const Vec3& c) {
    return std::acos(std::clamp(Dot(c, centre) / Norm(c), -1.0, 1.0)) < 0.5;
  });
  EXPECT_TRUE(holed.ok());
  HoleFillOptions options;
  options.direct_solve = true;
  options.shape = shape;
  absl::StatusOr<HoleFill> fill = FillHole(holed->mesh, HoleLoop(holed->mesh), options);
  EXPECT_TRUE(fill.ok()) << fill.status();
  double worst = 0;
  for (const Vec3& p : fill->positions) worst = std::max(worst, std::abs(Norm(p) - 1));
  return worst;
}

TEST(HoleFillTest, CotangentWeightsStayOnTheSphereAtAnySpacingWhereUniformOnesBulge) {
  FillShapeOptions cotangent;
  cotangent.weights = FairingWeights::kCotangent;
  EXPECT_LT(WorstSphereDeviation(cotangent), 0.02);  // measured 0.9 %
  cotangent.spacing_scale = 0.5;
  EXPECT_LT(WorstSphereDeviation(cotangent), 0.02);  // measured 1.4 %
  // Uniform weights on a layout finer than the surface steepen the fill's slope at the rim.
  FillShapeOptions uniform;
  uniform.spacing_scale = 0.5;
  EXPECT_GT(WorstSphereDeviation(uniform), 0.05);  // measured 10.7 %
}

TEST(HoleFillTest, ACotangentFillOfAPlanarHoleStaysInItsPlane) {
  const analytic::SubMesh holed = GridWithRoundHole(60, 0.2);
  HoleFillOptions options;
  options.direct_solve = true;
  options.shape.weights = FairingWeights::kCotangent;
  absl::StatusOr<HoleFill> fill = FillHole(holed.mesh, HoleLoop(holed.mesh), options);
  ASSERT_TRUE(fill.ok()) << fill.status();
  const std::size_t n = HoleLoop(holed.mesh).vertices.size();
  double rim_radius = 0;
  for (std::size_t i = 0; i < n; ++i) {
    rim_radius =
        std::max(rim_radius, std::hypot(fill->positions[i].x - 0.5, fill->positions[i].y - 0.5));
  }
  for (const Vec3& p : fill->positions) {
    EXPECT_NEAR(p.z, 0.0, 1e-12);
    EXPECT_LE(std::hypot(p.x - 0.5, p.y - 0.5), rim_radius);  // no fold out of the hole
  }
  EXPECT_TRUE(TriangleMesh::Create(fill->positions, fill->triangles).ok());
}

// The mean edge length of a fill's triangles.
double MeanEdgeLength(const HoleFill& fill) {
  double sum = 0;
  for (const Triangle& t : fill.triangles) {
    for (int k = 0; k < 3; ++k)
      sum += Distance(fill.positions[t[k]], fill.positions[t[(k + 1) % 3]]);
  }
  return sum / static_cast<double>(3 * fill.triangles.size());
}

TEST(HoleFillTest, TheSpacingFollowsTheSurroundingEdgesOrItsScale) {
  const analytic::SubMesh holed = GridWithRoundHole(60, 0.2);
  const BoundaryLoop loop = HoleLoop(holed.mesh);
  // The surface's edges at the rim: the grid's sides and diagonals.
  double surface_sum = 0;
  std::size_t surface_count = 0;
  for (VertexId v : loop.vertices) {
    for (HalfedgeId corner : holed.mesh.vertex_corners(v)) {
      for (VertexId u : holed.mesh.triangle(TriangleMesh::face_of(corner))) {
        if (u == v) continue;
        surface_sum += Distance(holed.mesh.position(u), holed.mesh.position(v));
        ++surface_count;
      }
    }
  }
  const double surface_edge = surface_sum / static_cast<double>(surface_count);
  HoleFillOptions options;
  options.direct_solve = true;
  options.max_vertices = 1000000;  // no grading: every ring at the spacing asked for
  absl::StatusOr<HoleFill> rim = FillHole(holed.mesh, loop, options);
  options.shape.spacing = FillSpacing::kSurroundingEdges;
  absl::StatusOr<HoleFill> surroundings = FillHole(holed.mesh, loop, options);
  options.shape.spacing = FillSpacing::kRimArc;
  options.shape.spacing_scale = 0.5;
  absl::StatusOr<HoleFill> finer = FillHole(holed.mesh, loop, options);
  ASSERT_TRUE(rim.ok() && surroundings.ok() && finer.ok());
  // The staircase rim is longer than the circle it follows, so its spacing is finer than the
  // grid's; the surroundings' spacing matches the grid (the rim's own edges aside).
  EXPECT_LT(MeanEdgeLength(*rim), 0.9 * MeanEdgeLength(*surroundings));
  EXPECT_NEAR(MeanEdgeLength(*surroundings) / surface_edge, 1.0, 0.2);
  EXPECT_GT(finer->positions.size(), 2 * rim->positions.size());  // measured 2.9 x
}

TEST(HoleFillTest, RejectsOptionsThatDoNotGoTogether) {
  const analytic::SubMesh holed = GridWithRoundHole(20, 0.2);
  const BoundaryLoop loop = HoleLoop(holed.mesh);
  for (double scale : {0.0, -1.0, std::nan(""), std::numeric_limits<double>::infinity()}) {
    HoleFillOptions options;
    options.shape.spacing_scale = scale;
    EXPECT_EQ(FillHole(holed.mesh, loop, options).status().code(),
              absl::StatusCode::kInvalidArgument)
        << scale;
  }
  HoleFillOptions iterative_cotangent;
  iterative_cotangent.shape.weights = FairingWeights::kCotangent;
  EXPECT_EQ(FillHole(holed.mesh, loop, iterative_cotangent).status().code(),
            absl::StatusCode::kInvalidArgument);
  HoleFillOptions curvature_continuous_cotangent = iterative_cotangent;
  curvature_continuous_cotangent.direct_solve = true;
  curvature_continuous_cotangent.continuity = 2;
  EXPECT_EQ(FillHole(holed.mesh, loop, curvature_continuous_cotangent).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(HoleFillTest, LongLoopsAreGradedToTheVertexBudget) {
  const analytic::SubMesh holed = GridWithRoundHole(200, 0.3);
  const BoundaryLoop loop = HoleLoop(holed.mesh);
  const std::size_t n = loop.vertices.size();
  ASSERT_GT(n * n / (4 * std::numbers::pi), 4096.0);  // the rim's spacing would not fit
  absl::StatusOr<HoleFill> graded = FillHole(holed.mesh, loop);
  ASSERT_TRUE(graded.ok()) << graded.status();
  EXPECT_LE(graded->positions.size(), 4096u);
  EXPECT_TRUE(TriangleMesh::Create(graded->positions, graded->triangles).ok());
  HoleFillOptions unbounded;
  unbounded.max_vertices = 1000000;
  absl::StatusOr<HoleFill> fine = FillHole(holed.mesh, loop, unbounded);
  ASSERT_TRUE(fine.ok()) << fine.status();
  EXPECT_GT(fine->positions.size(), 2 * graded->positions.size());
}

TEST(HoleFillTest, RejectsLoopsThatBoundNothing) {
  const analytic::SubMesh holed = GridWithRoundHole(20, 0.2);
  BoundaryLoop two;
  two.vertices = {0, 1};
  absl::StatusOr<HoleFill> fill = FillHole(holed.mesh, two);
  EXPECT_EQ(fill.status().code(), absl::StatusCode::kInvalidArgument);
  BoundaryLoop same;  // zero perimeter
  same.vertices = {5, 5, 5};
  EXPECT_EQ(FillHole(holed.mesh, same).status().code(), absl::StatusCode::kInvalidArgument);
}

double Bumps(double x, double y) {
  return 0.02 * std::sin(2 * std::numbers::pi * x / 0.1) * std::sin(2 * std::numbers::pi * y / 0.1);
}

TEST(FillCalibrationTest, ASmoothSurfaceNeedsNoStretch) {
  const analytic::SubMesh holed = GridWithRoundHole(120, 0.1);
  const absl::StatusOr<FillStretch> stretch = MeasureFillStretch(holed.mesh, HoleLoop(holed.mesh));
  ASSERT_TRUE(stretch.ok()) << stretch.status();
  EXPECT_EQ(stretch->sites, 3);
  EXPECT_GE(stretch->factor, 1.0);
  EXPECT_LT(stretch->factor, 1.01);  // measured 1 (the clamp: the fill is a little long)
}

TEST(FillCalibrationTest, ADetailedSurfaceStretchesTheFill) {
  const analytic::SubMesh holed = GridWithRoundHole(160, 0.1, Bumps);
  const BoundaryLoop loop = HoleLoop(holed.mesh);
  const absl::StatusOr<FillStretch> stretch = MeasureFillStretch(holed.mesh, loop);
  ASSERT_TRUE(stretch.ok()) << stretch.status();
  EXPECT_EQ(stretch->sites, 3);
  EXPECT_GT(stretch->factor, 1.04);  // measured 1.067
}

TEST(FillCalibrationTest, TheFactorDoesNotDependOnTheThreadCount) {
  // With several threads the disks are measured ahead, side by side; the sites taken, and so
  // the factor, must be those of the one-by-one rule. At the second radius the candidate disks
  // only just fit beside the hole: measured, 4 of the 7 tried reach the grid's border, so the
  // rule takes the disks after them, and the disks measured ahead are partly in vain.
  for (const auto& [cells, radius] : {std::pair{160, 0.1}, std::pair{160, 0.1183}}) {
    const analytic::SubMesh holed = GridWithRoundHole(cells, radius, Bumps);
    const BoundaryLoop loop = HoleLoop(holed.mesh);
    FillStretchOptions serial, parallel;
    serial.execution.threads = 1;
    parallel.execution.threads = 4;
    const absl::StatusOr<FillStretch> a = MeasureFillStretch(holed.mesh, loop, serial);
    const absl::StatusOr<FillStretch> b = MeasureFillStretch(holed.mesh, loop, parallel);
    ASSERT_TRUE(a.ok() && b.ok());
    EXPECT_GT(a->sites, 0) << radius;
    EXPECT_EQ(a->sites, b->sites) << radius;
    EXPECT_EQ(a->attempts, b->attempts) << radius;
    EXPECT_EQ(a->factor, b->factor) << radius;
    if (radius > 0.11) EXPECT_GT(a->attempts, a->sites);  // the case of disks that do not fit
  }
}

TEST(FillCalibrationTest, NoRoomBesideTheHoleLeavesTheFillAsItIs) {
  // The hole takes most of the grid: no calibration disk fits between it and the border.
  const analytic::SubMesh holed = GridWithRoundHole(40, 0.4);
  const absl::StatusOr<FillStretch> stretch = MeasureFillStretch(holed.mesh, HoleLoop(holed.mesh));
  ASSERT_TRUE(stretch.ok()) << stretch.status();
  EXPECT_EQ(stretch->sites, 0);
  EXPECT_EQ(stretch->factor, 1.0);
}

// The cut a calibration disk is measured on, traced in place, against the copy of the surface
// without the disk's faces that it stands in for: the same rim (vertices, order, perimeter) and
// bit for bit the same distances across its fill where the copy has one loop of vertices that
// were interior before, and no rim where the copy is no valid mesh or has no such single loop.
TEST(FillCalibrationTest, ADiskCutInPlaceIsTheCopyItStandsFor) {
  absl::StatusOr<TriangleMesh> bunny = LoadMesh(GEODESIC_DATA_DIR "/bunny.obj");
  ASSERT_TRUE(bunny.ok()) << bunny.status();
  const analytic::SubMesh holed = GridWithRoundHole(60, 0.1, Bumps);
  int fitted = 0, refused = 0;
  for (const TriangleMesh* surface : {&holed.mesh, static_cast<const TriangleMesh*>(&*bunny)}) {
    const FastMarchingSolver solver(*surface);
    const double edge = AnalyzeMesh(*surface).mean_edge_length;
    const VertexId step = static_cast<VertexId>(surface->num_vertices() / 25);
    for (VertexId centre = 0; centre < surface->num_vertices(); centre += step) {
      for (double radius : {2.5 * edge, 7.0 * edge}) {
        const SurfacePoint c = SurfacePoint::AtVertex(centre);
        FastMarchingOptions ball_options;
        ball_options.max_distance = radius;
        const absl::StatusOr<DistanceField> ball = solver.Compute({&c, 1}, ball_options);
        ASSERT_TRUE(ball.ok()) << ball.status();
        std::vector<VertexId> inside;
        std::vector<Triangle> kept;
        for (VertexId v = 0; v < surface->num_vertices(); ++v) {
          if (std::isfinite(ball->distance[v])) inside.push_back(v);
        }
        for (const Triangle& t : surface->triangles()) {
          if (std::none_of(t.begin(), t.end(),
                           [&](VertexId v) { return std::isfinite(ball->distance[v]); })) {
            kept.push_back(t);
          }
        }
        const absl::StatusOr<TriangleMesh> copy = TriangleMesh::Create(
            std::vector<Vec3>(surface->positions().begin(), surface->positions().end()), kept);
        std::vector<BoundaryLoop> rims;
        if (copy.ok()) {
          for (const BoundaryLoop& loop : AnalyzeMesh(*copy).boundary_loops) {
            if (std::none_of(loop.vertices.begin(), loop.vertices.end(),
                             [&](VertexId v) { return surface->is_boundary_vertex(v); })) {
              rims.push_back(loop);
            }
          }
        }
        const std::optional<DiskCut> cut = CutOutDisk(*surface, inside);
        if (rims.size() != 1) {
          EXPECT_FALSE(cut.has_value()) << "centre " << centre << ", radius " << radius;
          ++refused;
          continue;
        }
        ASSERT_TRUE(cut.has_value()) << "centre " << centre << ", radius " << radius;
        EXPECT_EQ(cut->rim.vertices, rims[0].vertices);
        EXPECT_EQ(cut->rim.perimeter, rims[0].perimeter);
        const std::size_t n = rims[0].vertices.size();
        const std::vector<std::size_t> from = {0, n / 3};
        HoleFillOptions on_copy, in_place;
        on_copy.direct_solve = in_place.direct_solve = true;
        in_place.absent_faces = cut->removed;
        const absl::StatusOr<std::vector<double>> expected =
            FillDistancesFrom(*copy, rims[0], from, on_copy);
        const absl::StatusOr<std::vector<double>> got =
            FillDistancesFrom(*surface, cut->rim, from, in_place);
        ASSERT_EQ(expected.ok(), got.ok());
        if (expected.ok()) EXPECT_EQ(*got, *expected);  // bit for bit
        ++fitted;
      }
    }
  }
  EXPECT_GT(fitted, 10);
  EXPECT_GT(refused, 5);  // disks that reach the hole or the border
}

// Counts the polls of a computation that is not cancelled, when `after` is 0; otherwise fires on
// the `after`-th poll.
CancelCallback CountingCancel(int after, std::shared_ptr<int> polls) {
  return [polls, after] { return ++*polls >= after && after > 0; };
}

// Runs `compute` once to count its polls, then cancels it at the first, a middle and the last
// one: stopped anywhere, it reports Cancelled rather than a result of what it had done so far.
template <typename Compute>
void ExpectCancelledAtEveryStage(const Compute& compute) {
  auto counted = std::make_shared<int>(0);
  ASSERT_TRUE(compute(CountingCancel(0, counted)).ok());
  const int total = *counted;
  ASSERT_GE(total, 3);
  for (int after : {1, total / 2, total}) {
    EXPECT_EQ(compute(CountingCancel(after, std::make_shared<int>(0))).status().code(),
              absl::StatusCode::kCancelled)
        << "cancelled at poll " << after << " of " << total;
  }
}

TEST(HoleFillTest, ACancelledFillReportsCancelled) {
  const analytic::SubMesh holed = GridWithRoundHole(120, 0.1);
  const BoundaryLoop loop = HoleLoop(holed.mesh);
  ExpectCancelledAtEveryStage([&](CancelCallback cancel) {
    HoleFillOptions options;
    // One thread: the polls then come in a fixed order, so "the last poll" is well defined.
    options.execution = {std::move(cancel), 1};
    return FillCrossingDistances(holed.mesh, loop, options);
  });
}

TEST(FillCalibrationTest, ACancelledCalibrationReportsCancelled) {
  const analytic::SubMesh holed = GridWithRoundHole(120, 0.1);
  const BoundaryLoop loop = HoleLoop(holed.mesh);
  ExpectCancelledAtEveryStage([&](CancelCallback cancel) {
    FillStretchOptions options;
    // One thread: the polls then come in a fixed order, so "the last poll" is well defined.
    options.execution = {std::move(cancel), 1};
    return MeasureFillStretch(holed.mesh, loop, options);
  });
}

}  // namespace
}  // namespace geodesic
