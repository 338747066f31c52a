// Open-boundary fast marching: known answers across holes (plane, sphere, cylinder), the
// properties every result must have, the closed-mesh identity and error handling.
#include "core/open_boundary_fmm.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <memory>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "core/error_metrics.h"
#include "core/hole_punching.h"
#include "core/mesh_io.h"
#include "core/prepared_mesh.h"
#include "gtest/gtest.h"
#include "tests/analytic_meshes.h"

namespace geodesic {
namespace {

using analytic::RemoveFacesWhere;
using analytic::SubMesh;

struct Fields {
  DistanceField fmm;
  OpenBoundaryField open;
};

// The pairwise crossing model whose tables several tests below are about.
OpenBoundaryOptions TableModel() {
  OpenBoundaryOptions options;
  options.patch_model = PatchModel::kFairedFill;
  return options;
}

Fields SolveBoth(const PreparedMesh& prepared, VertexId source, double lambda = 0.5,
                 PatchModel model = OpenBoundaryOptions{}.patch_model) {
  const SurfacePoint s = SurfacePoint::AtVertex(source);
  absl::StatusOr<DistanceField> fmm = prepared.fast_marching().Compute({&s, 1});
  EXPECT_TRUE(fmm.ok()) << fmm.status();
  OpenBoundaryOptions options;
  options.lambda = lambda;
  options.patch_model = model;
  absl::StatusOr<OpenBoundaryField> open = prepared.open_boundary().Compute({&s, 1}, *fmm, options);
  EXPECT_TRUE(open.ok()) << open.status();
  return {*std::move(fmm), *std::move(open)};
}

// Checks D(source) = 0, chord <= D <= D_fmm and no NaN, vertex by vertex.
void ExpectBoundsHold(const TriangleMesh& mesh, VertexId source, const Fields& f) {
  EXPECT_EQ(f.open.distance[source], 0.0);
  for (VertexId v = 0; v < mesh.num_vertices(); ++v) {
    const double d = f.open.distance[v];
    ASSERT_FALSE(std::isnan(d)) << v;
    EXPECT_LE(d, f.fmm.distance[v]) << v;
    EXPECT_GE(d, Distance(mesh.position(v), mesh.position(source)) * (1 - 1e-12)) << v;
  }
}

// Mean relative error of a holed-mesh field against a truth given on the holed vertices.
double MeanError(std::span<const double> field, const std::vector<double>& truth) {
  return MeanRelativeError(field, truth).mean;
}

TEST(OpenBoundaryTest, FlatGridWithHolesApproachesEuclideanDistance) {
  // Two square holes between the source and most of the grid. The plane is flat, so the
  // distance on the complete plane is Euclidean.
  const TriangleMesh grid = analytic::MakeGrid(60, 60, 1.0);
  absl::StatusOr<SubMesh> holed = RemoveFacesWhere(grid, [](const Vec3& c) {
    const bool hole_a = std::abs(c.x - 0.35) < 0.08 && std::abs(c.y - 0.4) < 0.12;
    const bool hole_b = std::hypot(c.x - 0.65, c.y - 0.65) < 0.1;
    return hole_a || hole_b;
  });
  ASSERT_TRUE(holed.ok()) << holed.status();
  auto prepared = PreparedMesh::Create(std::move(holed->mesh));
  ASSERT_EQ(prepared->analysis().boundary_loops.size(), 3u);  // outer border + two holes
  const VertexId source = holed->new_vertex[analytic::GridVertex(60, 6, 8)];
  std::vector<double> truth(prepared->mesh().num_vertices());
  for (VertexId v = 0; v < truth.size(); ++v) {
    truth[v] = Distance(prepared->mesh().position(v), prepared->mesh().position(source));
  }
  const Fields f = SolveBoth(*prepared, source);
  ExpectBoundsHold(prepared->mesh(), source, f);
  const double e_fmm = MeanError(f.fmm.distance, truth);
  const double e_open = MeanError(f.open.distance, truth);
  EXPECT_GT(e_fmm, 2e-3);          // the holes matter
  EXPECT_LT(e_open, 0.2 * e_fmm);  // measured 0.143
  EXPECT_GT(f.open.shadow_count, 0u);
  EXPECT_GT(f.open.corrected_count, 0u);
}

TEST(OpenBoundaryTest, SphereWithHolesApproachesTheClosedSphere) {
  // Two round holes of angular radius 0.35 on the unit icosphere; the reference is plain FMM on
  // the closed sphere, so only the error the holes cause is measured (E_hole).
  const TriangleMesh sphere = analytic::MakeIcosphere(5);
  const Vec3 hole_centres[] = {{1, 0.2, 0}, {-0.3, 1, 0.4}};
  absl::StatusOr<SubMesh> holed = RemoveFacesWhere(sphere, [&](const Vec3& c) {
    for (const Vec3& h : hole_centres) {
      if (std::acos(std::clamp(Dot(c, h) / Norm(c) / Norm(h), -1.0, 1.0)) < 0.35) return true;
    }
    return false;
  });
  ASSERT_TRUE(holed.ok()) << holed.status();
  auto prepared = PreparedMesh::Create(std::move(holed->mesh));
  ASSERT_EQ(prepared->analysis().boundary_loops.size(), 2u);
  // Source on the far side of the first hole from most of the sphere.
  VertexId source = 0;
  double best = -2;
  for (VertexId v = 0; v < prepared->mesh().num_vertices(); ++v) {
    const double along = Dot(prepared->mesh().position(v), Vec3{0.8, 0.0, -0.6});
    if (along > best) best = along, source = v;
  }
  const SurfacePoint closed_source = SurfacePoint::AtVertex(holed->original_vertex[source]);
  absl::StatusOr<DistanceField> closed = ComputeFastMarching(sphere, {&closed_source, 1});
  ASSERT_TRUE(closed.ok());
  const SurfacePoint s = SurfacePoint::AtVertex(source);
  absl::StatusOr<DistanceField> fmm = prepared->fast_marching().Compute({&s, 1});
  ASSERT_TRUE(fmm.ok());
  auto e_hole = [&](std::span<const double> field) {
    return MeanRelativeError(field, closed->distance, holed->original_vertex).mean;
  };
  const double e_fmm = e_hole(fmm->distance);
  EXPECT_GT(e_fmm, 3e-3);  // measured 0.64 %
  // Measured ratios: faired fill (the default) 0.033, conservative 0.26, normal arc 0.023 (exact
  // on a sphere), boundary rule alone 0.60.
  const std::pair<PatchModel, double> expected_ratio[] = {{PatchModel::kFairedFill, 0.06},
                                                          {PatchModel::kConservative, 0.35},
                                                          {PatchModel::kNormalArc, 0.05},
                                                          {PatchModel::kNone, 0.75}};
  for (auto [model, bound] : expected_ratio) {
    OpenBoundaryOptions options;
    options.patch_model = model;
    absl::StatusOr<OpenBoundaryField> open =
        prepared->open_boundary().Compute({&s, 1}, *fmm, options);
    ASSERT_TRUE(open.ok());
    ExpectBoundsHold(prepared->mesh(), source, {*fmm, *open});
    EXPECT_LT(e_hole(open->distance), bound * e_fmm) << static_cast<int>(model);
  }
}

TEST(OpenBoundaryTest, CylinderWithHoleApproachesUnrolledDistance) {
  const double radius = 0.5, height = 3.0;
  const TriangleMesh cylinder = analytic::MakeOpenCylinder(radius, height, 96, 180);
  absl::StatusOr<SubMesh> holed = RemoveFacesWhere(cylinder, [&](const Vec3& c) {
    const double angle = std::atan2(c.y, c.x);
    return std::hypot(radius * angle, c.z - 1.2) < 0.35;  // a disk around angle 0, z = 1.2
  });
  ASSERT_TRUE(holed.ok()) << holed.status();
  auto prepared = PreparedMesh::Create(std::move(holed->mesh));
  // Source on the line angle = 0 below the hole: the hole hides the strip above it.
  VertexId source = 0;
  double best = 1e9;
  for (VertexId v = 0; v < prepared->mesh().num_vertices(); ++v) {
    const Vec3 p = prepared->mesh().position(v);
    const double miss = std::hypot(p.x - radius, p.y, p.z - 0.4);
    if (miss < best) best = miss, source = v;
  }
  auto unrolled = [&](const Vec3& a, const Vec3& b) {
    double dtheta = std::abs(std::atan2(a.y, a.x) - std::atan2(b.y, b.x));
    dtheta = std::min(dtheta, 2 * std::numbers::pi - dtheta);
    return std::hypot(radius * dtheta, a.z - b.z);
  };
  const Vec3 s = prepared->mesh().position(source);
  std::vector<double> truth(prepared->mesh().num_vertices());
  for (VertexId v = 0; v < truth.size(); ++v) truth[v] = unrolled(prepared->mesh().position(v), s);
  const Fields f = SolveBoth(*prepared, source);
  ExpectBoundsHold(prepared->mesh(), source, f);
  const double e_fmm = MeanError(f.fmm.distance, truth);
  const double e_open = MeanError(f.open.distance, truth);
  EXPECT_GT(e_fmm, 2e-3);
  EXPECT_LT(e_open, 0.15 * e_fmm);  // measured 0.098
}

TEST(OpenBoundaryTest, SourceOnTheRimOfAHole) {
  // A source on a boundary vertex is where the wave starts, not a restart around the hole: its
  // neighbourhood is not in shadow, and the hole still shadows the side facing away.
  const TriangleMesh grid = analytic::MakeGrid(50, 50, 1.0);
  absl::StatusOr<SubMesh> holed =
      RemoveFacesWhere(grid, [](const Vec3& c) { return std::hypot(c.x - 0.5, c.y - 0.5) < 0.12; });
  ASSERT_TRUE(holed.ok());
  auto prepared = PreparedMesh::Create(std::move(holed->mesh));
  const int hole = prepared->analysis().boundary_loops[0].perimeter < 3 ? 0 : 1;
  const VertexId source = prepared->analysis().boundary_loops[hole].vertices[0];
  ASSERT_TRUE(prepared->mesh().is_boundary_vertex(source));
  const Fields f = SolveBoth(*prepared, source);
  ExpectBoundsHold(prepared->mesh(), source, f);
  EXPECT_GT(f.open.shadow_count, 0u);
  EXPECT_EQ(f.open.shadow[source], 0);
  for (HalfedgeId corner : prepared->mesh().vertex_corners(source)) {
    for (VertexId v : prepared->mesh().triangle(TriangleMesh::face_of(corner))) {
      EXPECT_EQ(f.open.shadow[v], 0) << v;  // reached straight from the source
    }
  }
  std::vector<double> truth(prepared->mesh().num_vertices());
  for (VertexId v = 0; v < truth.size(); ++v) {
    truth[v] = Distance(prepared->mesh().position(v), prepared->mesh().position(source));
  }
  EXPECT_LT(MeanError(f.open.distance, truth), 0.5 * MeanError(f.fmm.distance, truth));
}

TEST(OpenBoundaryTest, ClosedMeshGivesThePlainFieldBitForBit) {
  auto sphere = PreparedMesh::Create(analytic::MakeIcosphere(4));
  const Fields f = SolveBoth(*sphere, 11);
  EXPECT_EQ(f.open.distance, f.fmm.distance);
  EXPECT_EQ(f.open.shadow_count, 0u);
  absl::StatusOr<TriangleMesh> bunny = LoadMesh(GEODESIC_DATA_DIR "/bunny.obj");
  ASSERT_TRUE(bunny.ok()) << bunny.status();
  auto prepared = PreparedMesh::Create(*std::move(bunny));
  for (double lambda : {0.0, 0.5, 1.0}) {
    const Fields g = SolveBoth(*prepared, 9631, lambda);
    EXPECT_EQ(g.open.distance, g.fmm.distance);
  }
}

TEST(OpenBoundaryTest, PunchedBunnyStaysWithinBoundsForEveryLambda) {
  absl::StatusOr<TriangleMesh> bunny = LoadMesh(GEODESIC_DATA_DIR "/bunny.obj");
  ASSERT_TRUE(bunny.ok()) << bunny.status();
  for (std::uint64_t seed : {1, 2, 3}) {
    HolePunchOptions punch;
    punch.num_holes = 3;
    punch.radius_fraction = 0.08;
    punch.seed = seed;
    punch.keep_vertex = 9631;
    absl::StatusOr<PunchedMesh> holed = PunchHoles(*bunny, punch);
    ASSERT_TRUE(holed.ok()) << holed.status();
    auto prepared = PreparedMesh::Create(std::move(holed->mesh));
    for (double lambda : {0.0, 0.5, 1.0}) {
      ExpectBoundsHold(prepared->mesh(), *holed->kept_vertex,
                       SolveBoth(*prepared, *holed->kept_vertex, lambda));
    }
  }
}

// Locks the accuracy the default model (the marched fill) and the faired-fill tables reach on
// the bundled meshes: E_hole ratio per configuration (3 holes of radius 0.07 sqrt(area), seeds
// 1-4), each bound about 15 % above what was measured, and the median. A change to a crossing
// model or the march that loses accuracy fails here.
TEST(OpenBoundaryTest, PunchedMeshesKeepTheirMeasuredAccuracy) {
  struct Case {
    const char* file;
    VertexId source;
    double marched_fill_bound[4];  // per seed 1-4, the default model
    double faired_fill_bound[4];   // the pairwise tables
  };
  const Case cases[] = {
      // Marched fill measured 0.252 0.073 0.072 0.090; faired-fill tables 0.522 0.099 0.190
      // 0.075 (the conservative model: 0.657 0.467 0.181 0.268).
      {"bunny.obj", 9631, {0.29, 0.084, 0.083, 0.104}, {0.60, 0.115, 0.22, 0.09}},
      // Marched fill measured 0.518 0.058 0.039 0.328 (seed 4: the finer fill no longer folds at
      // its rim and is crossed; the coarser calibrated fill did and was left open, 0.766);
      // faired-fill tables 0.848 0.130 0.144 0.750 (conservative: 0.919 0.390 0.219 0.706).
      {"max_planck.obj", 2000, {0.60, 0.067, 0.045, 0.38}, {0.98, 0.155, 0.175, 0.86}},
  };
  for (PatchModel model : {PatchModel::kMarchedFill, PatchModel::kFairedFill}) {
    std::vector<double> ratios;
    for (const Case& c : cases) {
      absl::StatusOr<TriangleMesh> mesh = LoadMesh(std::string(GEODESIC_DATA_DIR "/") + c.file);
      ASSERT_TRUE(mesh.ok()) << mesh.status();
      const SurfacePoint closed_source = SurfacePoint::AtVertex(c.source);
      absl::StatusOr<DistanceField> closed = ComputeFastMarching(*mesh, {&closed_source, 1});
      ASSERT_TRUE(closed.ok());
      const double* bound =
          model == PatchModel::kMarchedFill ? c.marched_fill_bound : c.faired_fill_bound;
      for (std::uint64_t seed = 1; seed <= 4; ++seed) {
        HolePunchOptions punch;
        punch.num_holes = 3;
        punch.radius_fraction = 0.07;
        punch.seed = seed;
        punch.keep_vertex = c.source;
        absl::StatusOr<PunchedMesh> holed = PunchHoles(*mesh, punch);
        ASSERT_TRUE(holed.ok()) << holed.status();
        auto prepared = PreparedMesh::Create(std::move(holed->mesh));
        const Fields f = SolveBoth(*prepared, *holed->kept_vertex, 0.5, model);
        ExpectBoundsHold(prepared->mesh(), *holed->kept_vertex, f);
        const double e_fmm =
            MeanRelativeError(f.fmm.distance, closed->distance, holed->original_vertex).mean;
        const double e_open =
            MeanRelativeError(f.open.distance, closed->distance, holed->original_vertex).mean;
        EXPECT_LT(e_open, bound[seed - 1] * e_fmm) << c.file << " seed " << seed;
        ratios.push_back(e_open / e_fmm);
      }
    }
    ASSERT_EQ(ratios.size(), 8u);
    std::sort(ratios.begin(), ratios.end());
    const double median = 0.5 * (ratios[3] + ratios[4]);
    if (model == PatchModel::kMarchedFill) {
      EXPECT_LT(median, 0.095);  // measured 0.082
    } else {
      EXPECT_LT(median, 0.195);  // measured 0.167 (conservative: 0.428)
    }
  }
}

// A holed mesh with its closed version (the same mesh without the hole) and one source.
struct HoleCase {
  TriangleMesh closed;
  SubMesh holed;
  Vec3 source_near;  // the source is the holed mesh's vertex nearest to this point
};

// The field of the default options next to the one that does not cross the hole and the one
// of `wide` options, their E_hole against the closed mesh, and the hole's model.
struct HoleRun {
  const HoleModel* hole = nullptr;
  OpenBoundaryField crossed, not_crossed, wide;
  double e_fmm = 0, e_crossed = 0, e_not_crossed = 0, e_wide = 0;
};

HoleRun RunHoleCase(const HoleCase& c, const PreparedMesh& prepared,
                    const OpenBoundaryOptions& wide) {
  HoleRun run;
  VertexId source = 0;
  double best = 1e9;
  for (VertexId v = 0; v < prepared.mesh().num_vertices(); ++v) {
    const double miss = Distance(prepared.mesh().position(v), c.source_near);
    if (miss < best) best = miss, source = v;
  }
  const SurfacePoint closed_source = SurfacePoint::AtVertex(c.holed.original_vertex[source]);
  absl::StatusOr<DistanceField> closed = ComputeFastMarching(c.closed, {&closed_source, 1});
  EXPECT_TRUE(closed.ok());
  const Fields f = SolveBoth(prepared, source, 0.5, PatchModel::kFairedFill);
  ExpectBoundsHold(prepared.mesh(), source, f);
  run.crossed = f.open;
  const SurfacePoint s = SurfacePoint::AtVertex(source);
  OpenBoundaryOptions no_crossing;
  no_crossing.patch_model = PatchModel::kNone;
  absl::StatusOr<OpenBoundaryField> plain =
      prepared.open_boundary().Compute({&s, 1}, f.fmm, no_crossing);
  absl::StatusOr<OpenBoundaryField> widened =
      prepared.open_boundary().Compute({&s, 1}, f.fmm, wide);
  EXPECT_TRUE(plain.ok() && widened.ok());
  run.not_crossed = *std::move(plain);
  run.wide = *std::move(widened);
  auto e_hole = [&](std::span<const double> field) {
    return MeanRelativeError(field, closed->distance, c.holed.original_vertex).mean;
  };
  run.e_fmm = e_hole(f.fmm.distance);
  run.e_crossed = e_hole(run.crossed.distance);
  run.e_not_crossed = e_hole(run.not_crossed.distance);
  run.e_wide = e_hole(run.wide.distance);
  // The one loop that bounds a disk-like hole (a grid's outer border does not).
  for (const HoleModel& hole : prepared.open_boundary().hole_models()) {
    if (hole.usable()) run.hole = &hole;
  }
  return run;
}

// A unit sphere stretched 4 times along -z below its equator and cut open 3.8 below it, with a
// hole over its top: the cap of angular radius 60 degrees, a bump whose total curvature is well
// beyond the gate.
HoleCase StretchedSphereWithTopHole() {
  const TriangleMesh sphere = analytic::MakeIcosphere(5);
  std::vector<Vec3> positions(sphere.positions().begin(), sphere.positions().end());
  for (Vec3& p : positions) {
    if (p.z < 0) p.z *= 4;
  }
  absl::StatusOr<TriangleMesh> stretched = TriangleMesh::Create(
      std::move(positions),
      std::vector<Triangle>(sphere.triangles().begin(), sphere.triangles().end()));
  EXPECT_TRUE(stretched.ok()) << stretched.status();
  absl::StatusOr<SubMesh> open =
      RemoveFacesWhere(*stretched, [&](const Vec3& c) { return c.z < -3.8; });
  EXPECT_TRUE(open.ok()) << open.status();
  absl::StatusOr<SubMesh> holed =
      RemoveFacesWhere(open->mesh, [](const Vec3& c) { return c.z > 0.5 * Norm(c); });
  EXPECT_TRUE(holed.ok()) << holed.status();
  // Just below the rim: the hole hides the way over the top to the other side.
  return {std::move(open->mesh), *std::move(holed), {0.94, 0, 0.34}};
}

// The saddle z = 1.5 (x^2 - y^2) over [-half, half]^2 with a round hole of radius 0.4 at its
// centre, where the surface is most curved (total curvature about -2.6).
HoleCase SaddleWithCentralHole(double half, int cells) {
  const TriangleMesh grid = analytic::MakeGrid(cells, cells, 2 * half);
  std::vector<Vec3> positions(grid.positions().begin(), grid.positions().end());
  for (Vec3& p : positions) {
    p.x -= half;
    p.y -= half;
    p.z = 1.5 * (p.x * p.x - p.y * p.y);
  }
  absl::StatusOr<TriangleMesh> saddle =
      TriangleMesh::Create(std::move(positions),
                           std::vector<Triangle>(grid.triangles().begin(), grid.triangles().end()));
  EXPECT_TRUE(saddle.ok()) << saddle.status();
  absl::StatusOr<SubMesh> holed =
      RemoveFacesWhere(*saddle, [](const Vec3& c) { return std::hypot(c.x, c.y) < 0.4; });
  EXPECT_TRUE(holed.ok()) << holed.status();
  return {*std::move(saddle), *std::move(holed), {-0.75, 0, 1.5 * 0.75 * 0.75}};
}

OpenBoundaryOptions WideGate(double curvature) {
  OpenBoundaryOptions wide = TableModel();
  wide.max_patch_curvature = 2 * std::abs(curvature);
  return wide;
}

TEST(OpenBoundaryTest, ABumpBeyondTheCurvatureGateIsNotCrossed) {
  const HoleCase c = StretchedSphereWithTopHole();
  auto prepared = PreparedMesh::Create(c.holed.mesh);
  const HoleRun probe = RunHoleCase(c, *prepared, {});
  ASSERT_NE(probe.hole, nullptr);
  const double curvature = probe.hole->total_curvature();
  EXPECT_GT(curvature, OpenBoundaryOptions{}.max_patch_curvature);  // measured 2.66
  const HoleRun run = RunHoleCase(c, *prepared, WideGate(curvature));
  EXPECT_EQ(run.crossed.distance, run.not_crossed.distance);
  // With the gate above it the bump is crossed (here the fill happens to be right: the hidden
  // cap is part of a sphere).
  EXPECT_NE(run.wide.distance, run.not_crossed.distance);
  EXPECT_GT(run.e_fmm, 3e-3);  // measured 0.71 %
}

TEST(OpenBoundaryTest, ASaddleBeyondTheCurvatureGateIsCrossedWhereItsFillWasCalibrated) {
  const HoleCase c = SaddleWithCentralHole(2.0, 160);
  auto prepared = PreparedMesh::Create(c.holed.mesh);
  const HoleRun run = RunHoleCase(c, *prepared, {});
  ASSERT_NE(run.hole, nullptr);
  EXPECT_LT(run.hole->total_curvature(), -OpenBoundaryOptions{}.max_patch_curvature);
  EXPECT_GT(run.hole->fill_calibration_sites(), 0);
  EXPECT_NE(run.crossed.distance, run.not_crossed.distance);
  // Measured (K = -2.35, 3 disks): plain FMM 2.79 %, not crossed 1.92 %, crossed 0.021 %.
  EXPECT_LT(run.e_crossed, 0.05 * run.e_not_crossed);
}

TEST(OpenBoundaryTest, ASaddleBeyondTheCurvatureGateIsNotCrossedWhereNoCalibrationDiskFits) {
  // The same saddle cut at +-0.9: every disk of the hole's radius beside it reaches the border.
  const HoleCase c = SaddleWithCentralHole(0.9, 72);
  auto prepared = PreparedMesh::Create(c.holed.mesh);
  const HoleRun probe = RunHoleCase(c, *prepared, {});
  ASSERT_NE(probe.hole, nullptr);
  const double curvature = probe.hole->total_curvature();
  EXPECT_LT(curvature, -OpenBoundaryOptions{}.max_patch_curvature);
  EXPECT_TRUE(probe.hole->HasTable(PatchModel::kFairedFill));  // the query did reach it
  EXPECT_EQ(probe.hole->fill_calibration_sites(), 0);
  EXPECT_EQ(probe.crossed.distance, probe.not_crossed.distance);
  const HoleRun run = RunHoleCase(c, *prepared, WideGate(curvature));
  EXPECT_NE(run.wide.distance, run.not_crossed.distance);  // the uncalibrated saddle
}

TEST(OpenBoundaryTest, ReusedReferenceGivesTheSameField) {
  const TriangleMesh grid = analytic::MakeGrid(30, 30, 1.0);
  absl::StatusOr<SubMesh> holed =
      RemoveFacesWhere(grid, [](const Vec3& c) { return std::hypot(c.x - 0.5, c.y - 0.5) < 0.15; });
  ASSERT_TRUE(holed.ok());
  auto prepared = PreparedMesh::Create(std::move(holed->mesh));
  const SurfacePoint s = SurfacePoint::AtVertex(3);
  absl::StatusOr<DistanceField> reference = prepared->fast_marching().Compute({&s, 1});
  ASSERT_TRUE(reference.ok());
  for (double lambda : {0.0, 0.3, 1.0}) {
    OpenBoundaryOptions options;
    options.lambda = lambda;
    absl::StatusOr<OpenBoundaryField> reused =
        prepared->open_boundary().Compute({&s, 1}, *reference, options);
    absl::StatusOr<OpenBoundaryField> fresh = prepared->open_boundary().Compute({&s, 1}, options);
    ASSERT_TRUE(reused.ok() && fresh.ok());
    EXPECT_EQ(reused->distance, fresh->distance);
    EXPECT_EQ(reused->shadow, fresh->shadow);
  }
}

// Two round holes in a grid: one between the source and the far side, one in a corner the
// source's wave reaches directly (its rim casts no shadow of its own).
SubMesh GridWithTwoHoles() {
  const TriangleMesh grid = analytic::MakeGrid(50, 50, 1.0);
  absl::StatusOr<SubMesh> holed = RemoveFacesWhere(grid, [](const Vec3& c) {
    return std::hypot(c.x - 0.5, c.y - 0.5) < 0.15 || std::hypot(c.x - 0.12, c.y - 0.88) < 0.05;
  });
  EXPECT_TRUE(holed.ok()) << holed.status();
  return *std::move(holed);
}

TEST(OpenBoundaryTest, CrossingTablesAreBuiltByTheFirstQueryThatCrossesTheHole) {
  const SubMesh holed = GridWithTwoHoles();
  auto prepared = PreparedMesh::Create(holed.mesh);
  const std::deque<HoleModel>& holes = prepared->open_boundary().hole_models();
  for (const HoleModel& hole : holes) EXPECT_FALSE(hole.HasTable(PatchModel::kFairedFill));

  const SurfacePoint s = SurfacePoint::AtVertex(holed.new_vertex[analytic::GridVertex(50, 2, 2)]);
  absl::StatusOr<DistanceField> fmm = prepared->fast_marching().Compute({&s, 1});
  ASSERT_TRUE(fmm.ok());
  for (const HoleModel& hole : holes) EXPECT_FALSE(hole.HasTable(PatchModel::kFairedFill));

  absl::StatusOr<OpenBoundaryField> open =
      prepared->open_boundary().Compute({&s, 1}, *fmm, TableModel());
  ASSERT_TRUE(open.ok()) << open.status();
  int built = 0;
  for (const HoleModel& hole : holes) {
    const std::vector<VertexId>& rim = hole.vertices();
    const bool in_shadow =
        std::any_of(rim.begin(), rim.end(), [&](VertexId v) { return open->shadow[v] != 0; });
    const bool crossed = hole.usable() && in_shadow;
    EXPECT_EQ(hole.HasTable(PatchModel::kFairedFill), crossed);
    built += crossed;
  }
  EXPECT_GE(built, 1);
  EXPECT_LT(built, static_cast<int>(holes.size()));  // the outer border is never crossed

  // A second mesh with every table built up front gives the same field.
  auto eager = PreparedMesh::Create(holed.mesh);
  ASSERT_TRUE(eager->open_boundary().BuildHoleTables(TableModel()).ok());
  absl::StatusOr<OpenBoundaryField> again =
      eager->open_boundary().Compute({&s, 1}, *fmm, TableModel());
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again->distance, open->distance);
}

TEST(OpenBoundaryTest, ACancelledTableBuildIsRedoneByTheNextQuery) {
  const SubMesh holed = GridWithTwoHoles();
  const SurfacePoint s = SurfacePoint::AtVertex(holed.new_vertex[analytic::GridVertex(50, 2, 2)]);
  auto reference_mesh = PreparedMesh::Create(holed.mesh);
  absl::StatusOr<DistanceField> fmm = reference_mesh->fast_marching().Compute({&s, 1});
  ASSERT_TRUE(fmm.ok());
  // The polls of the table builds: those of a first query minus those of a second one.
  auto count_polls = [&] {
    auto polls = std::make_shared<int>(0);
    OpenBoundaryOptions counting = TableModel();
    counting.execution.cancel = [polls] { return ++*polls < 0; };
    absl::StatusOr<OpenBoundaryField> field =
        reference_mesh->open_boundary().Compute({&s, 1}, *fmm, counting);
    EXPECT_TRUE(field.ok());
    return std::make_pair(*polls, field.ok() ? field->distance : std::vector<double>{});
  };
  const auto [first_polls, expected] = count_polls();
  const int build = first_polls - count_polls().first;
  ASSERT_GE(build, 3);

  for (int after : {1, build / 2, build}) {
    auto prepared = PreparedMesh::Create(holed.mesh);
    OpenBoundaryOptions options = TableModel();
    auto count = std::make_shared<int>(0);
    options.execution.cancel = [count, after] { return ++*count >= after; };
    EXPECT_EQ(prepared->open_boundary().Compute({&s, 1}, *fmm, options).status().code(),
              absl::StatusCode::kCancelled)
        << "cancelled at poll " << after << " of " << build;
    // The hole being built when the query stopped has no table; a table built before is kept.
    const std::deque<HoleModel>& holes = prepared->open_boundary().hole_models();
    EXPECT_TRUE(std::any_of(holes.begin(), holes.end(), [](const HoleModel& hole) {
      return hole.usable() && !hole.HasTable(PatchModel::kFairedFill);
    }));
    absl::StatusOr<OpenBoundaryField> open =
        prepared->open_boundary().Compute({&s, 1}, *fmm, TableModel());
    ASSERT_TRUE(open.ok()) << open.status();
    EXPECT_EQ(open->distance, expected) << "after a cancel at poll " << after;
    EXPECT_GT(open->corrected_count, 0u);
  }
}

TEST(OpenBoundaryTest, RejectsBadParameters) {
  auto prepared = PreparedMesh::Create(analytic::MakeGrid(6, 6, 1.0));
  const SurfacePoint s = SurfacePoint::AtVertex(0);
  absl::StatusOr<DistanceField> reference = prepared->fast_marching().Compute({&s, 1});
  ASSERT_TRUE(reference.ok());
  for (double lambda : {-0.1, 1.1, std::nan("")}) {
    OpenBoundaryOptions options;
    options.lambda = lambda;
    absl::Status status = prepared->open_boundary().Compute({&s, 1}, *reference, options).status();
    EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument) << lambda;
    EXPECT_NE(status.message().find("lambda"), std::string::npos);
  }
  DistanceField wrong_size = *reference;
  wrong_size.distance.pop_back();
  EXPECT_EQ(prepared->open_boundary().Compute({&s, 1}, wrong_size).status().code(),
            absl::StatusCode::kInvalidArgument);
  const SurfacePoint bad = SurfacePoint::AtVertex(999);
  EXPECT_EQ(prepared->open_boundary().Compute({&bad, 1}).status().code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace geodesic
