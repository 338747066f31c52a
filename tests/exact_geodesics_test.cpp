// The benchmarks' exact ground truth (bench/exact_geodesics.h, CGAL): known answers on analytic
// meshes, unreachable vertices, and the disk cache.
#include "bench/exact_geodesics.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "tests/analytic_meshes.h"

namespace geodesic::bench {
namespace {

// On a flat convex square the geodesic is the straight segment: exact = Euclidean.
TEST(ExactGeodesicsTest, FlatGridIsEuclidean) {
  const TriangleMesh grid = analytic::MakeGrid(12, 12, 1.0);
  const VertexId source = analytic::GridVertex(12, 3, 5);
  absl::StatusOr<std::vector<double>> d = ComputeExactGeodesics(grid, source);
  ASSERT_TRUE(d.ok()) << d.status();
  ASSERT_EQ(d->size(), grid.num_vertices());
  for (VertexId v = 0; v < grid.num_vertices(); ++v) {
    EXPECT_NEAR((*d)[v], Distance(grid.position(v), grid.position(source)), 1e-12) << v;
  }
}

// On an icosphere the polyhedral distance lies between the chord and the great-circle arc of the
// sphere (the polyhedron is inscribed), and close to the arc.
TEST(ExactGeodesicsTest, IcosphereBetweenChordAndArc) {
  const TriangleMesh sphere = analytic::MakeIcosphere(3);
  const VertexId source = 7;
  absl::StatusOr<std::vector<double>> d = ComputeExactGeodesics(sphere, source);
  ASSERT_TRUE(d.ok()) << d.status();
  const Vec3 s = sphere.position(source);
  double worst_relative_gap = 0;
  for (VertexId v = 0; v < sphere.num_vertices(); ++v) {
    if (v == source) {
      EXPECT_EQ((*d)[v], 0.0);
      continue;
    }
    const Vec3 p = sphere.position(v);
    const double chord = Distance(p, s);
    const double arc = std::acos(std::clamp(Dot(p, s) / (Norm(p) * Norm(s)), -1.0, 1.0));
    EXPECT_GE((*d)[v], chord - 1e-12) << v;
    EXPECT_LE((*d)[v], arc + 1e-12) << v;
    worst_relative_gap = std::max(worst_relative_gap, (arc - (*d)[v]) / arc);
  }
  // 642 vertices: the inscribed polyhedron is about 0.5 % shorter than the sphere at most.
  EXPECT_LT(worst_relative_gap, 0.01);
}

TEST(ExactGeodesicsTest, IsolatedVertexIsUnreachable) {
  const TriangleMesh grid = analytic::MakeGrid(2, 2, 1.0);
  std::vector<Vec3> positions(grid.positions().begin(), grid.positions().end());
  std::vector<Triangle> triangles(grid.triangles().begin(), grid.triangles().end());
  positions.push_back({5, 5, 5});
  absl::StatusOr<TriangleMesh> mesh = TriangleMesh::Create(positions, triangles);
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  const VertexId isolated = static_cast<VertexId>(positions.size() - 1);

  absl::StatusOr<std::vector<double>> from_corner = ComputeExactGeodesics(*mesh, 0);
  ASSERT_TRUE(from_corner.ok()) << from_corner.status();
  EXPECT_TRUE(std::isinf((*from_corner)[isolated]));
  EXPECT_GT((*from_corner)[isolated], 0);

  absl::StatusOr<std::vector<double>> from_isolated = ComputeExactGeodesics(*mesh, isolated);
  ASSERT_TRUE(from_isolated.ok()) << from_isolated.status();
  EXPECT_EQ((*from_isolated)[isolated], 0.0);
  EXPECT_TRUE(std::isinf((*from_isolated)[0]));
}

TEST(ExactGeodesicsTest, RejectsSourceOutOfRange) {
  const TriangleMesh grid = analytic::MakeGrid(2, 2, 1.0);
  absl::StatusOr<std::vector<double>> d = ComputeExactGeodesics(grid, 9);
  EXPECT_EQ(d.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(d.status().message().find("9"), std::string::npos) << d.status();
}

TEST(ExactGeodesicsTest, CacheReturnsTheSameFieldAndSurvivesCorruption) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    ("exact_geodesics_test_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  const TriangleMesh sphere = analytic::MakeIcosphere(2);

  ExactGeodesics first(sphere, dir.string());
  absl::StatusOr<ExactField> computed = first.FromVertex(3);
  ASSERT_TRUE(computed.ok()) << computed.status();
  EXPECT_FALSE(computed->from_cache);
  ASSERT_TRUE(std::filesystem::exists(first.CachePath(3)));

  ExactGeodesics second(sphere, dir.string());
  absl::StatusOr<ExactField> cached = second.FromVertex(3);
  ASSERT_TRUE(cached.ok()) << cached.status();
  EXPECT_TRUE(cached->from_cache);
  EXPECT_EQ(cached->distance, computed->distance);

  // A different mesh never reads this entry: the key includes the content hash.
  const TriangleMesh finer = analytic::MakeIcosphere(3);
  EXPECT_NE(MeshContentHash(finer), MeshContentHash(sphere));
  EXPECT_NE(ExactGeodesics(finer, dir.string()).CachePath(3), first.CachePath(3));

  // A truncated file is ignored and rewritten.
  std::filesystem::resize_file(first.CachePath(3), 40);
  absl::StatusOr<ExactField> recomputed = ExactGeodesics(sphere, dir.string()).FromVertex(3);
  ASSERT_TRUE(recomputed.ok()) << recomputed.status();
  EXPECT_FALSE(recomputed->from_cache);
  EXPECT_EQ(recomputed->distance, computed->distance);

  // Prefill skips what is cached and computes the rest on two threads.
  const std::vector<VertexId> sources = {3, 5, 11, 5};
  ASSERT_TRUE(PrefillExactCache(sphere, dir.string(), sources, 2).ok());
  for (VertexId s : {5u, 11u}) {
    absl::StatusOr<ExactField> f = ExactGeodesics(sphere, dir.string()).FromVertex(s);
    ASSERT_TRUE(f.ok()) << f.status();
    EXPECT_TRUE(f->from_cache) << s;
    absl::StatusOr<std::vector<double>> direct = ComputeExactGeodesics(sphere, s);
    ASSERT_TRUE(direct.ok());
    EXPECT_EQ(f->distance, *direct) << s;
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace geodesic::bench
