#include "core/boundary_analysis.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <set>
#include <vector>

#include "core/mesh_io.h"
#include "tests/analytic_meshes.h"

namespace geodesic {
namespace {

// Twice the signed area of the loop projected on the xy plane (shoelace formula).
double SignedAreaXY(const TriangleMesh& mesh, const BoundaryLoop& loop) {
  double twice_area = 0;
  for (std::size_t i = 0; i < loop.vertices.size(); ++i) {
    const Vec3& a = mesh.position(loop.vertices[i]);
    const Vec3& b = mesh.position(loop.vertices[(i + 1) % loop.vertices.size()]);
    twice_area += a.x * b.y - b.x * a.y;
  }
  return 0.5 * twice_area;
}

// Consecutive loop vertices (cyclically) must share a boundary edge of the mesh.
void ExpectLoopFollowsBoundaryEdges(const TriangleMesh& mesh, const BoundaryLoop& loop) {
  std::set<std::pair<VertexId, VertexId>> boundary_edges;
  for (HalfedgeId h = 0; h < 3 * mesh.num_faces(); ++h) {
    if (mesh.opposite(h) != kInvalidIndex) continue;
    const Triangle& t = mesh.triangle(TriangleMesh::face_of(h));
    boundary_edges.insert(std::minmax(t[h % 3], t[(h % 3 + 1) % 3]));
  }
  std::set<VertexId> seen;
  double perimeter = 0;
  for (std::size_t i = 0; i < loop.vertices.size(); ++i) {
    const VertexId a = loop.vertices[i];
    const VertexId b = loop.vertices[(i + 1) % loop.vertices.size()];
    EXPECT_TRUE(boundary_edges.count(std::minmax(a, b))) << a << " - " << b;
    EXPECT_TRUE(seen.insert(a).second) << "vertex " << a << " appears twice";
    perimeter += Distance(mesh.position(a), mesh.position(b));
  }
  EXPECT_NEAR(loop.perimeter, perimeter, 1e-12 * perimeter);
}

TEST(BoundaryAnalysisTest, ClosedIcosphere) {
  const TriangleMesh sphere = analytic::MakeIcosphere(3);
  const MeshAnalysis a = AnalyzeMesh(sphere);
  EXPECT_EQ(a.num_vertices, 642u);
  EXPECT_EQ(a.num_faces, 1280u);
  EXPECT_EQ(a.num_edges, 1920u);
  EXPECT_TRUE(a.watertight);
  EXPECT_EQ(a.euler_characteristic, 2);
  EXPECT_EQ(a.genus, 0);
  EXPECT_EQ(a.num_components, 1u);
  EXPECT_EQ(a.num_isolated_vertices, 0u);
  EXPECT_TRUE(a.boundary_loops.empty());
  for (int loop : a.boundary_loop_of_vertex) EXPECT_EQ(loop, -1);
  // Inscribed polyhedron: a little less area than the sphere, within 1 % at this level.
  EXPECT_LT(a.total_area, 4 * std::numbers::pi);
  EXPECT_GT(a.total_area, 0.99 * 4 * std::numbers::pi);
  EXPECT_LE(a.bounding_box.max.x, 1 + 1e-12);
  EXPECT_GE(a.bounding_box.min.z, -1 - 1e-12);
  EXPECT_GT(a.bounding_box.diagonal(), 0.98 * 2 * std::sqrt(3.0));
}

TEST(BoundaryAnalysisTest, SingleSquareMeanEdgeLength) {
  const MeshAnalysis a = AnalyzeMesh(analytic::MakeGrid(1, 1, 1.0));
  EXPECT_EQ(a.num_edges, 5u);
  EXPECT_DOUBLE_EQ(a.mean_edge_length, (4 + std::sqrt(2.0)) / 5);
  EXPECT_DOUBLE_EQ(a.total_area, 1.0);
}

TEST(BoundaryAnalysisTest, GridHasOneLoopAroundItsSquare) {
  const double size = 2.0;
  const TriangleMesh grid = analytic::MakeGrid(4, 3, size);
  const MeshAnalysis a = AnalyzeMesh(grid);
  EXPECT_FALSE(a.watertight);
  EXPECT_EQ(a.euler_characteristic, 1);
  EXPECT_EQ(a.genus, 0);
  EXPECT_EQ(a.num_components, 1u);
  ASSERT_EQ(a.boundary_loops.size(), 1u);
  const BoundaryLoop& loop = a.boundary_loops[0];
  EXPECT_EQ(loop.vertices.size(), 2u * (4 + 3));
  EXPECT_NEAR(loop.perimeter, 4 * size, 1e-12);
  ExpectLoopFollowsBoundaryEdges(grid, loop);
  // The faces are counter-clockwise seen from +z, and the loop runs with them.
  EXPECT_NEAR(SignedAreaXY(grid, loop), size * size, 1e-12);
  EXPECT_NEAR(a.total_area, size * size, 1e-12);
  EXPECT_EQ(a.bounding_box.min, (Vec3{0, 0, 0}));
  EXPECT_EQ(a.bounding_box.max, (Vec3{size, size, 0}));
  for (VertexId v = 0; v < grid.num_vertices(); ++v) {
    EXPECT_EQ(a.boundary_loop_of_vertex[v], grid.is_boundary_vertex(v) ? 0 : -1) << v;
  }
}

TEST(BoundaryAnalysisTest, HoledGridHasTwoLoopsLongestFirst) {
  const TriangleMesh grid = analytic::MakeGrid(20, 20, 1.0);
  absl::StatusOr<analytic::SubMesh> holed = analytic::RemoveFacesWhere(grid, [](const Vec3& c) {
    return Distance(c, {0.5, 0.5, 0}) < 0.2;
  });
  ASSERT_TRUE(holed.ok()) << holed.status();
  const MeshAnalysis a = AnalyzeMesh(holed->mesh);
  EXPECT_EQ(a.genus, 0);
  EXPECT_EQ(a.euler_characteristic, 0);
  ASSERT_EQ(a.boundary_loops.size(), 2u);
  EXPECT_NEAR(a.boundary_loops[0].perimeter, 4.0, 1e-12);
  EXPECT_LT(a.boundary_loops[1].perimeter, a.boundary_loops[0].perimeter);
  // The hole's rim lies around the removed disk of radius 0.2 (cells are 0.05 wide).
  EXPECT_GT(a.boundary_loops[1].perimeter, 2 * std::numbers::pi * 0.15);
  for (const BoundaryLoop& loop : a.boundary_loops) {
    ExpectLoopFollowsBoundaryEdges(holed->mesh, loop);
  }
  // Outer loop counter-clockwise, the hole's clockwise (both follow the faces).
  EXPECT_GT(SignedAreaXY(holed->mesh, a.boundary_loops[0]), 0);
  EXPECT_LT(SignedAreaXY(holed->mesh, a.boundary_loops[1]), 0);
  for (VertexId v : a.boundary_loops[1].vertices) {
    EXPECT_EQ(a.boundary_loop_of_vertex[v], 1);
    EXPECT_LT(Distance(holed->mesh.position(v), {0.5, 0.5, 0}), 0.3);
  }
}

TEST(BoundaryAnalysisTest, OpenCylinderHasTwoRimLoops) {
  const int around = 16;
  const TriangleMesh cylinder = analytic::MakeOpenCylinder(1.0, 2.0, around, 4);
  const MeshAnalysis a = AnalyzeMesh(cylinder);
  EXPECT_EQ(a.euler_characteristic, 0);
  EXPECT_EQ(a.genus, 0);
  EXPECT_EQ(a.num_components, 1u);
  ASSERT_EQ(a.boundary_loops.size(), 2u);
  const double rim = around * 2 * std::sin(std::numbers::pi / around);
  std::set<double> rim_heights;
  for (const BoundaryLoop& loop : a.boundary_loops) {
    EXPECT_EQ(loop.vertices.size(), static_cast<std::size_t>(around));
    EXPECT_NEAR(loop.perimeter, rim, 1e-12);
    ExpectLoopFollowsBoundaryEdges(cylinder, loop);
    const double z = cylinder.position(loop.vertices[0]).z;
    for (VertexId v : loop.vertices) EXPECT_EQ(cylinder.position(v).z, z);
    rim_heights.insert(z);
  }
  EXPECT_EQ(rim_heights, (std::set<double>{0.0, 2.0}));
}

TEST(BoundaryAnalysisTest, TorusHasGenusOne) {
  const MeshAnalysis a = AnalyzeMesh(analytic::MakeTorus(2.0, 0.5, 24, 12));
  EXPECT_TRUE(a.watertight);
  EXPECT_EQ(a.euler_characteristic, 0);
  EXPECT_EQ(a.genus, 1);
  // Area of the torus 4 pi^2 R r, approached from below by the inscribed mesh.
  EXPECT_NEAR(a.total_area, 4 * std::numbers::pi * std::numbers::pi * 2.0 * 0.5, 0.05 * 39.5);
}

// A Klein bottle (the figure-8 immersion) as an n x m grid of quads whose last column is glued to
// the first with v -> -v: closed, Euler characteristic 0, not orientable.
TriangleMesh MakeKleinBottle(int n, int m) {
  std::vector<Vec3> positions;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < m; ++j) {
      // Half a step off v = 0 keeps the vertices off the immersion's self-intersection circle.
      const double u = 2 * std::numbers::pi * i / n;
      const double v = 2 * std::numbers::pi * (j + 0.5) / m;
      const double r = 3 + std::cos(u / 2) * std::sin(v) - std::sin(u / 2) * std::sin(2 * v);
      positions.push_back({r * std::cos(u), r * std::sin(u),
                           std::sin(u / 2) * std::sin(v) + std::cos(u / 2) * std::sin(2 * v)});
    }
  }
  const auto vertex = [&](int i, int j) {
    if (i == n) {  // the glued column: (2 pi, v) is (0, -v)
      i = 0;
      j = m - 1 - j;
    }
    return static_cast<VertexId>(i * m + (j % m + m) % m);
  };
  std::vector<Triangle> triangles;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < m; ++j) {
      const VertexId a = vertex(i, j), b = vertex(i + 1, j), c = vertex(i + 1, j + 1),
                     d = vertex(i, j + 1);
      triangles.push_back({a, b, c});
      triangles.push_back({a, c, d});
    }
  }
  absl::StatusOr<TriangleMesh> mesh = TriangleMesh::Create(positions, triangles);
  EXPECT_TRUE(mesh.ok()) << mesh.status();
  return *std::move(mesh);
}

// A Moebius strip: n quads around a circle with a half twist, one boundary loop.
TriangleMesh MakeMoebiusStrip(int n) {
  std::vector<Vec3> positions;
  for (int i = 0; i < n; ++i) {
    const double u = 2 * std::numbers::pi * i / n;
    for (double w : {-0.3, 0.3}) {
      positions.push_back({(1 + w * std::cos(u / 2)) * std::cos(u),
                           (1 + w * std::cos(u / 2)) * std::sin(u), w * std::sin(u / 2)});
    }
  }
  std::vector<Triangle> triangles;
  for (int i = 0; i < n; ++i) {
    const VertexId a = 2 * i, b = 2 * i + 1;
    // Across the seam the strip's two sides swap.
    const VertexId c = i + 1 < n ? 2 * (i + 1) : 1, d = i + 1 < n ? 2 * (i + 1) + 1 : 0;
    triangles.push_back({a, c, d});
    triangles.push_back({a, d, b});
  }
  absl::StatusOr<TriangleMesh> mesh = TriangleMesh::Create(positions, triangles);
  EXPECT_TRUE(mesh.ok()) << mesh.status();
  return *std::move(mesh);
}

TEST(BoundaryAnalysisTest, AKleinBottleIsNotOrientableAndHasNoOrientableGenus) {
  const MeshAnalysis a = AnalyzeMesh(MakeKleinBottle(24, 12));
  EXPECT_FALSE(a.orientable);
  EXPECT_FALSE(a.watertight) << "a Klein bottle encloses no volume";
  EXPECT_EQ(a.euler_characteristic, 0);
  EXPECT_EQ(a.genus, 0);
  EXPECT_EQ(a.nonorientable_genus, 2);  // two cross-caps
  EXPECT_TRUE(a.boundary_loops.empty());
}

TEST(BoundaryAnalysisTest, AMoebiusStripIsNotOrientable) {
  const MeshAnalysis a = AnalyzeMesh(MakeMoebiusStrip(20));
  EXPECT_FALSE(a.orientable);
  EXPECT_EQ(a.boundary_loops.size(), 1u);
  EXPECT_EQ(a.euler_characteristic, 0);
  EXPECT_EQ(a.nonorientable_genus, 1);  // a disc with one cross-cap
  EXPECT_EQ(a.genus, 0);
}

// Orientability is a property of the surface, not of how its faces happen to be listed: a
// sphere with faces flipped is orientable (and watertight) all the same.
TEST(BoundaryAnalysisTest, InconsistentlyListedFacesOfAnOrientableSurfaceAreOrientable) {
  const TriangleMesh sphere = analytic::MakeIcosphere(2);
  std::vector<Triangle> triangles(sphere.triangles().begin(), sphere.triangles().end());
  for (std::size_t f = 0; f < triangles.size(); f += 3) std::swap(triangles[f][0], triangles[f][1]);
  absl::StatusOr<TriangleMesh> flipped = TriangleMesh::Create(
      std::vector<Vec3>(sphere.positions().begin(), sphere.positions().end()), triangles);
  ASSERT_TRUE(flipped.ok()) << flipped.status();
  const MeshAnalysis a = AnalyzeMesh(*flipped);
  EXPECT_TRUE(a.orientable);
  EXPECT_TRUE(a.watertight);
  EXPECT_EQ(a.genus, 0);
  EXPECT_EQ(a.nonorientable_genus, 0);
  const MeshAnalysis torus = AnalyzeMesh(analytic::MakeTorus(2.0, 0.5, 24, 12));
  EXPECT_TRUE(torus.orientable);
  EXPECT_EQ(torus.genus, 1);
}

// Per component: a torus beside a Klein bottle has orientable genus 1 and two cross-caps.
TEST(BoundaryAnalysisTest, GenusAndCrossCapsAreSummedOverTheirOwnComponents) {
  const TriangleMesh torus = analytic::MakeTorus(2.0, 0.5, 12, 6);
  const TriangleMesh klein = MakeKleinBottle(16, 8);
  std::vector<Vec3> positions(torus.positions().begin(), torus.positions().end());
  std::vector<Triangle> triangles(torus.triangles().begin(), torus.triangles().end());
  const VertexId offset = static_cast<VertexId>(positions.size());
  for (const Vec3& p : klein.positions()) positions.push_back(p + Vec3{20, 0, 0});
  for (Triangle t : klein.triangles())
    triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
  absl::StatusOr<TriangleMesh> both = TriangleMesh::Create(positions, triangles);
  ASSERT_TRUE(both.ok()) << both.status();
  const MeshAnalysis a = AnalyzeMesh(*both);
  EXPECT_EQ(a.num_components, 2u);
  EXPECT_FALSE(a.orientable);
  EXPECT_EQ(a.genus, 1);
  EXPECT_EQ(a.nonorientable_genus, 2);
}

TEST(BoundaryAnalysisTest, TwoComponentsAndAnIsolatedVertex) {
  const TriangleMesh grid = analytic::MakeGrid(2, 2, 1.0);
  const TriangleMesh sphere = analytic::MakeIcosphere(0);
  std::vector<Vec3> positions(grid.positions().begin(), grid.positions().end());
  std::vector<Triangle> triangles(grid.triangles().begin(), grid.triangles().end());
  const auto offset = static_cast<VertexId>(positions.size());
  for (const Vec3& p : sphere.positions()) positions.push_back(p + Vec3{5, 0, 0});
  for (Triangle t : sphere.triangles()) {
    for (VertexId& v : t) v += offset;
    triangles.push_back(t);
  }
  positions.push_back({-3, -3, -3});  // referenced by no face
  absl::StatusOr<TriangleMesh> mesh = TriangleMesh::Create(positions, triangles);
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  const MeshAnalysis a = AnalyzeMesh(*mesh);
  EXPECT_EQ(a.num_components, 2u);
  EXPECT_EQ(a.num_isolated_vertices, 1u);
  EXPECT_EQ(a.euler_characteristic, 1 + 2);  // disk + sphere
  EXPECT_EQ(a.genus, 0);
  EXPECT_FALSE(a.watertight);
  ASSERT_EQ(a.boundary_loops.size(), 1u);
  EXPECT_NEAR(a.boundary_loops[0].perimeter, 4.0, 1e-12);
  EXPECT_EQ(a.boundary_loop_of_vertex.back(), -1);
  EXPECT_EQ(a.bounding_box.min, (Vec3{-3, -3, -3}));
}

TEST(BoundaryAnalysisTest, MaxPlanckIsClosedGenusZero) {
  absl::StatusOr<TriangleMesh> mesh = LoadMesh(GEODESIC_DATA_DIR "/max_planck.obj");
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  const MeshAnalysis a = AnalyzeMesh(*mesh);
  EXPECT_TRUE(a.watertight);
  EXPECT_EQ(a.genus, 0);
  EXPECT_EQ(a.euler_characteristic, 2);
  EXPECT_EQ(a.num_components, 1u);
  EXPECT_EQ(a.num_edges, 5272u + 10540u - 2u);
  // Figures measured independently when the mesh was collected: mean edge 6.99, diagonal 461.0.
  EXPECT_NEAR(a.mean_edge_length, 6.99, 0.01);
  EXPECT_NEAR(a.bounding_box.diagonal(), 461.0, 0.1);
}

}  // namespace
}  // namespace geodesic
