#include "core/hole_punching.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <string>

#include "core/boundary_analysis.h"
#include "core/fast_marching.h"
#include "core/mesh_io.h"
#include "tests/analytic_meshes.h"

namespace geodesic {
namespace {

using ::testing::HasSubstr;

double SurfaceArea(const TriangleMesh& mesh) {
  double area = 0;
  for (const Triangle& t : mesh.triangles()) {
    const Vec3& a = mesh.position(t[0]);
    area += 0.5 * Norm(Cross(mesh.position(t[1]) - a, mesh.position(t[2]) - a));
  }
  return area;
}

std::vector<double> DistancesFrom(const TriangleMesh& mesh, VertexId v) {
  const SurfacePoint source = SurfacePoint::AtVertex(v);
  absl::StatusOr<DistanceField> field = ComputeFastMarching(mesh, {&source, 1});
  EXPECT_TRUE(field.ok()) << field.status();
  return field.ok() ? field->distance : std::vector<double>();
}

// Every promise of PunchedMesh that holds whatever the placement.
void ExpectConsistentWithOriginal(const TriangleMesh& original, const PunchedMesh& punched) {
  const TriangleMesh& mesh = punched.mesh;
  ASSERT_EQ(punched.original_vertex.size(), mesh.num_vertices());
  EXPECT_LT(mesh.num_vertices(), original.num_vertices());
  EXPECT_LT(mesh.num_faces(), original.num_faces());
  // The map is strictly increasing (vertices keep their relative order) and positions agree.
  for (VertexId v = 0; v < mesh.num_vertices(); ++v) {
    ASSERT_LT(punched.original_vertex[v], original.num_vertices());
    if (v > 0) EXPECT_LT(punched.original_vertex[v - 1], punched.original_vertex[v]);
    EXPECT_EQ(mesh.position(v), original.position(punched.original_vertex[v])) << "vertex " << v;
  }
  // Every face of the result is a face of the original, through the map.
  std::set<std::array<VertexId, 3>> original_faces;
  for (Triangle t : original.triangles()) {
    std::sort(t.begin(), t.end());
    original_faces.insert(t);
  }
  for (const Triangle& t : mesh.triangles()) {
    std::array<VertexId, 3> mapped = {punched.original_vertex[t[0]], punched.original_vertex[t[1]],
                                      punched.original_vertex[t[2]]};
    std::sort(mapped.begin(), mapped.end());
    EXPECT_TRUE(original_faces.count(mapped)) << "face not in the original";
  }
  // Hole centres lost all their faces, so they are gone.
  for (VertexId c : punched.hole_centers) {
    EXPECT_FALSE(
        std::binary_search(punched.original_vertex.begin(), punched.original_vertex.end(), c))
        << "centre " << c << " survived";
  }
}

TEST(HolePunchingTest, SphereGetsOneLoopPerHoleAndStaysOneComponent) {
  const TriangleMesh sphere = analytic::MakeIcosphere(4);
  HolePunchOptions options;
  options.num_holes = 3;
  options.radius_fraction = 0.08;
  options.seed = 7;
  options.keep_vertex = 0;
  absl::StatusOr<PunchedMesh> punched = PunchHoles(sphere, options);
  ASSERT_TRUE(punched.ok()) << punched.status();
  ExpectConsistentWithOriginal(sphere, *punched);
  EXPECT_EQ(punched->hole_centers.size(), 3u);

  const MeshAnalysis analysis = AnalyzeMesh(punched->mesh);
  EXPECT_EQ(analysis.boundary_loops.size(), 3u);
  EXPECT_EQ(analysis.num_components, 1u);
  EXPECT_EQ(analysis.genus, 0);
  EXPECT_EQ(analysis.euler_characteristic, 2 - 3);  // a sphere with three disks removed
  EXPECT_EQ(analysis.num_isolated_vertices, 0u);
}

TEST(HolePunchingTest, HolesHaveTheRequestedGeodesicRadius) {
  const TriangleMesh sphere = analytic::MakeIcosphere(4);
  HolePunchOptions options;
  options.num_holes = 2;
  options.radius_fraction = 0.1;
  options.seed = 3;
  absl::StatusOr<PunchedMesh> punched = PunchHoles(sphere, options);
  ASSERT_TRUE(punched.ok()) << punched.status();
  const double radius = 0.1 * std::sqrt(SurfaceArea(sphere));
  std::vector<std::uint8_t> kept(sphere.num_vertices(), 0);
  for (VertexId v : punched->original_vertex) kept[v] = 1;
  // Distance to the nearest hole centre.
  std::vector<double> nearest(sphere.num_vertices(), std::numeric_limits<double>::infinity());
  for (VertexId c : punched->hole_centers) {
    const std::vector<double> d = DistancesFrom(sphere, c);
    for (VertexId v = 0; v < sphere.num_vertices(); ++v) nearest[v] = std::min(nearest[v], d[v]);
  }
  for (VertexId v = 0; v < sphere.num_vertices(); ++v) {
    // Inside a ball every vertex went; well outside all balls (beyond a generous band for the
    // faces that straddle the rim) every vertex stayed.
    if (nearest[v] < radius) EXPECT_FALSE(kept[v]) << "vertex " << v << " at " << nearest[v];
    if (nearest[v] > 1.5 * radius) EXPECT_TRUE(kept[v]) << "vertex " << v << " at " << nearest[v];
  }
}

TEST(HolePunchingTest, KeepVertexSurvivesInsideAndAwayFromHoles) {
  const TriangleMesh sphere = analytic::MakeIcosphere(4);
  const double area = SurfaceArea(sphere);
  const double mean_edge = AnalyzeMesh(sphere).mean_edge_length;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    HolePunchOptions options;
    options.num_holes = 4;
    options.radius_fraction = 0.1;
    options.seed = seed;
    options.keep_vertex = 17;
    absl::StatusOr<PunchedMesh> punched = PunchHoles(sphere, options);
    ASSERT_TRUE(punched.ok()) << punched.status();
    ASSERT_TRUE(punched->kept_vertex.has_value());
    const VertexId kept = *punched->kept_vertex;
    EXPECT_EQ(punched->original_vertex[kept], 17u);
    EXPECT_FALSE(punched->mesh.is_boundary_vertex(kept));
    const std::vector<double> from_keep = DistancesFrom(sphere, 17);
    for (VertexId c : punched->hole_centers) {
      // The clearance the placement promises: radius plus one mean edge length.
      EXPECT_GE(from_keep[c], options.radius_fraction * std::sqrt(area) + 0.99 * mean_edge)
          << "seed " << seed;
    }
  }
}

TEST(HolePunchingTest, HoleCentersAreSeparated) {
  const TriangleMesh sphere = analytic::MakeIcosphere(4);
  HolePunchOptions options;
  options.num_holes = 5;
  options.radius_fraction = 0.08;
  options.seed = 11;
  absl::StatusOr<PunchedMesh> punched = PunchHoles(sphere, options);
  ASSERT_TRUE(punched.ok()) << punched.status();
  const double radius = 0.08 * std::sqrt(SurfaceArea(sphere));
  for (std::size_t i = 0; i < punched->hole_centers.size(); ++i) {
    const std::vector<double> d = DistancesFrom(sphere, punched->hole_centers[i]);
    for (std::size_t j = i + 1; j < punched->hole_centers.size(); ++j) {
      EXPECT_GT(d[punched->hole_centers[j]], 2 * radius);
    }
  }
  EXPECT_EQ(AnalyzeMesh(punched->mesh).boundary_loops.size(), 5u);
}

TEST(HolePunchingTest, GridKeepsItsOwnBoundaryAndAddsOneLoopPerHole) {
  const TriangleMesh grid = analytic::MakeGrid(40, 40, 1.0);
  HolePunchOptions options;
  options.num_holes = 2;
  options.radius_fraction = 0.08;
  options.seed = 5;
  options.keep_vertex = analytic::GridVertex(40, 20, 20);
  absl::StatusOr<PunchedMesh> punched = PunchHoles(grid, options);
  ASSERT_TRUE(punched.ok()) << punched.status();
  ExpectConsistentWithOriginal(grid, *punched);
  const MeshAnalysis analysis = AnalyzeMesh(punched->mesh);
  EXPECT_EQ(analysis.boundary_loops.size(), 3u);  // the square's rim and two holes
  EXPECT_EQ(analysis.num_components, 1u);
  // The outer rim is untouched: all 160 boundary vertices of the grid survive.
  std::size_t rim = 0;
  for (VertexId v : punched->original_vertex) {
    if (grid.is_boundary_vertex(v)) ++rim;
  }
  EXPECT_EQ(rim, 160u);
}

TEST(HolePunchingTest, BunnyGetsOneLoopPerHole) {
  absl::StatusOr<TriangleMesh> bunny = LoadMesh(std::string(GEODESIC_DATA_DIR) + "/bunny.obj");
  ASSERT_TRUE(bunny.ok()) << bunny.status();
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    HolePunchOptions options;
    options.num_holes = 3;
    options.radius_fraction = 0.06;
    options.seed = seed;
    options.keep_vertex = 1;
    absl::StatusOr<PunchedMesh> punched = PunchHoles(*bunny, options);
    ASSERT_TRUE(punched.ok()) << punched.status();
    ExpectConsistentWithOriginal(*bunny, *punched);
    const MeshAnalysis analysis = AnalyzeMesh(punched->mesh);
    EXPECT_EQ(analysis.boundary_loops.size(), 3u) << "seed " << seed;
    EXPECT_EQ(analysis.num_components, 1u) << "seed " << seed;
    ASSERT_TRUE(punched->kept_vertex.has_value());
    EXPECT_EQ(punched->original_vertex[*punched->kept_vertex], 1u);
    EXPECT_FALSE(punched->mesh.is_boundary_vertex(*punched->kept_vertex));
  }
}

// Large holes on a curved mesh: some balls are not convex, so removing their faces can leave a
// vertex whose remaining faces form two fans (seed 2 at radius 0.1 does on the bunny). The
// cleanup must turn every configuration into a valid manifold mesh with one loop per hole.
TEST(HolePunchingTest, LargeHolesOnBunnyLeaveManifoldMeshWithOneLoopPerHole) {
  absl::StatusOr<TriangleMesh> bunny = LoadMesh(std::string(GEODESIC_DATA_DIR) + "/bunny.obj");
  ASSERT_TRUE(bunny.ok()) << bunny.status();
  for (double radius : {0.1, 0.2}) {
    for (std::uint64_t seed = 1; seed <= 6; ++seed) {
      HolePunchOptions options;
      options.num_holes = 3;
      options.radius_fraction = radius;
      options.seed = seed;
      options.keep_vertex = 0;
      absl::StatusOr<PunchedMesh> punched = PunchHoles(*bunny, options);
      ASSERT_TRUE(punched.ok()) << "seed " << seed << " radius " << radius << ": "
                                << punched.status();
      ExpectConsistentWithOriginal(*bunny, *punched);
      const MeshAnalysis analysis = AnalyzeMesh(punched->mesh);
      EXPECT_EQ(analysis.boundary_loops.size(), 3u) << "seed " << seed << " radius " << radius;
      EXPECT_EQ(analysis.num_components, 1u) << "seed " << seed << " radius " << radius;
    }
  }
}

TEST(HolePunchingTest, SameSeedSameResultOtherSeedOtherCenters) {
  const TriangleMesh sphere = analytic::MakeIcosphere(3);
  HolePunchOptions options;
  options.num_holes = 3;
  options.radius_fraction = 0.08;
  options.seed = 42;
  absl::StatusOr<PunchedMesh> a = PunchHoles(sphere, options);
  absl::StatusOr<PunchedMesh> b = PunchHoles(sphere, options);
  options.seed = 43;
  absl::StatusOr<PunchedMesh> c = PunchHoles(sphere, options);
  ASSERT_TRUE(a.ok() && b.ok() && c.ok());
  EXPECT_EQ(a->hole_centers, b->hole_centers);
  EXPECT_EQ(a->original_vertex, b->original_vertex);
  ASSERT_EQ(a->mesh.num_faces(), b->mesh.num_faces());
  for (FaceId f = 0; f < a->mesh.num_faces(); ++f) {
    EXPECT_EQ(a->mesh.triangle(f), b->mesh.triangle(f));
  }
  EXPECT_NE(a->hole_centers, c->hole_centers);
}

TEST(HolePunchingTest, RejectsBadOptions) {
  const TriangleMesh sphere = analytic::MakeIcosphere(2);
  auto punch = [&](HolePunchOptions options) { return PunchHoles(sphere, options).status(); };
  HolePunchOptions options;

  options.num_holes = 0;
  EXPECT_TRUE(absl::IsInvalidArgument(punch(options)));
  EXPECT_THAT(punch(options).message(), HasSubstr("num_holes"));
  options = {};
  options.radius_fraction = 0;
  EXPECT_TRUE(absl::IsInvalidArgument(punch(options)));
  options.radius_fraction = 0.51;
  EXPECT_TRUE(absl::IsInvalidArgument(punch(options)));
  options.radius_fraction = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(absl::IsInvalidArgument(punch(options)));
  EXPECT_THAT(punch(options).message(), HasSubstr("radius_fraction"));
  options = {};
  options.keep_vertex = static_cast<VertexId>(sphere.num_vertices());
  EXPECT_TRUE(absl::IsInvalidArgument(punch(options)));
  EXPECT_THAT(punch(options).message(), HasSubstr("out of range"));
}

TEST(HolePunchingTest, ImpossiblePlacementFailsPrecondition) {
  const TriangleMesh sphere = analytic::MakeIcosphere(3);
  HolePunchOptions options;
  // Balls of radius 0.3 * sqrt(area) cover more than a quarter of the sphere each: 10 separated
  // ones cannot fit.
  options.num_holes = 10;
  options.radius_fraction = 0.3;
  const absl::Status status = PunchHoles(sphere, options).status();
  EXPECT_TRUE(absl::IsFailedPrecondition(status)) << status;
  EXPECT_THAT(status.message(), HasSubstr("10 holes"));
}

}  // namespace
}  // namespace geodesic
