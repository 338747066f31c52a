#include "core/triangle_mesh.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "absl/strings/str_format.h"
#include "tests/analytic_meshes.h"

namespace geodesic {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

std::string MessageOf(const absl::StatusOr<TriangleMesh>& mesh) {
  return std::string(mesh.status().message());
}

// A unit square split into two triangles, plus whatever the test appends.
std::vector<Vec3> SquarePositions() { return {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}; }
std::vector<Triangle> SquareTriangles() { return {{0, 1, 2}, {0, 2, 3}}; }

TEST(TriangleMeshCreateTest, AcceptsASquare) {
  absl::StatusOr<TriangleMesh> mesh = TriangleMesh::Create(SquarePositions(), SquareTriangles());
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  EXPECT_EQ(mesh->num_vertices(), 4u);
  EXPECT_EQ(mesh->num_faces(), 2u);
  EXPECT_EQ(mesh->num_edges(), 5u);
  EXPECT_TRUE(mesh->has_boundary());
  // The diagonal: corner 2 of face 0 runs 2 -> 0, corner 0 of face 1 runs 0 -> 2.
  EXPECT_EQ(mesh->opposite(TriangleMesh::halfedge(0, 2)), TriangleMesh::halfedge(1, 0));
  EXPECT_EQ(mesh->opposite(TriangleMesh::halfedge(1, 0)), TriangleMesh::halfedge(0, 2));
  EXPECT_EQ(mesh->opposite(TriangleMesh::halfedge(0, 0)), kInvalidIndex);
  EXPECT_DOUBLE_EQ(mesh->edge_length(TriangleMesh::halfedge(0, 2)), std::sqrt(2.0));
  EXPECT_DOUBLE_EQ(mesh->edge_length(TriangleMesh::halfedge(0, 0)), 1.0);
  EXPECT_EQ(mesh->vertex_corners(0).size(), 2u);
  EXPECT_EQ(mesh->vertex_corners(1).size(), 1u);
  for (VertexId v = 0; v < 4; ++v) EXPECT_TRUE(mesh->is_boundary_vertex(v)) << v;
  EXPECT_GT(mesh->memory_bytes(), 0u);
}

TEST(TriangleMeshCreateTest, ClosedSphereHasNoBoundary) {
  const TriangleMesh sphere = analytic::MakeIcosphere(1);
  EXPECT_FALSE(sphere.has_boundary());
  EXPECT_EQ(sphere.num_vertices(), 42u);
  EXPECT_EQ(sphere.num_faces(), 80u);
  EXPECT_EQ(sphere.num_edges(), 120u);
  for (HalfedgeId h = 0; h < 3 * sphere.num_faces(); ++h) {
    const HalfedgeId o = sphere.opposite(h);
    ASSERT_NE(o, kInvalidIndex) << h;
    EXPECT_EQ(sphere.opposite(o), h);
    EXPECT_DOUBLE_EQ(sphere.edge_length(o), sphere.edge_length(h));
  }
}

TEST(TriangleMeshCreateTest, RejectsNoVertices) {
  absl::StatusOr<TriangleMesh> mesh = TriangleMesh::Create({}, {});
  EXPECT_EQ(mesh.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(MessageOf(mesh), HasSubstr("no vertices"));
}

TEST(TriangleMeshCreateTest, RejectsNoFaces) {
  absl::StatusOr<TriangleMesh> mesh = TriangleMesh::Create(SquarePositions(), {});
  EXPECT_EQ(mesh.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(MessageOf(mesh), HasSubstr("no faces"));
}

TEST(TriangleMeshCreateTest, RejectsNanCoordinateNamingTheVertex) {
  std::vector<Vec3> positions = SquarePositions();
  positions[2].y = std::numeric_limits<double>::quiet_NaN();
  absl::StatusOr<TriangleMesh> mesh = TriangleMesh::Create(positions, SquareTriangles());
  EXPECT_EQ(mesh.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(MessageOf(mesh), AllOf(HasSubstr("vertex 2"), HasSubstr("non-finite")));
}

TEST(TriangleMeshCreateTest, RejectsInfiniteCoordinateNamingTheVertex) {
  std::vector<Vec3> positions = SquarePositions();
  positions[3].z = -std::numeric_limits<double>::infinity();
  absl::StatusOr<TriangleMesh> mesh = TriangleMesh::Create(positions, SquareTriangles());
  EXPECT_EQ(mesh.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(MessageOf(mesh), AllOf(HasSubstr("vertex 3"), HasSubstr("non-finite")));
}

TEST(TriangleMeshCreateTest, RejectsIndexOutOfRangeNamingFaceAndVertex) {
  std::vector<Triangle> triangles = SquareTriangles();
  triangles[1] = {0, 2, 7};
  absl::StatusOr<TriangleMesh> mesh = TriangleMesh::Create(SquarePositions(), triangles);
  EXPECT_EQ(mesh.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(MessageOf(mesh),
              AllOf(HasSubstr("face 1"), HasSubstr("vertex 7"), HasSubstr("4 vertices")));
}

TEST(TriangleMeshCreateTest, RejectsFaceRepeatingAVertex) {
  std::vector<Triangle> triangles = SquareTriangles();
  triangles.push_back({1, 3, 1});
  absl::StatusOr<TriangleMesh> mesh = TriangleMesh::Create(SquarePositions(), triangles);
  EXPECT_EQ(mesh.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(MessageOf(mesh), AllOf(HasSubstr("face 2"), HasSubstr("repeats")));
}

TEST(TriangleMeshCreateTest, RejectsZeroAreaFace) {
  std::vector<Vec3> positions = SquarePositions();
  positions.push_back({2, 0, 0});  // 4, on the line through 0 and 1
  std::vector<Triangle> triangles = SquareTriangles();
  triangles.push_back({0, 1, 4});
  absl::StatusOr<TriangleMesh> mesh = TriangleMesh::Create(positions, triangles);
  EXPECT_EQ(mesh.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(MessageOf(mesh), AllOf(HasSubstr("face 2"), HasSubstr("zero area")));
}

TEST(TriangleMeshCreateTest, RejectsFaceOnCoincidentPositions) {
  std::vector<Vec3> positions = SquarePositions();
  positions.push_back({1, 1, 0});  // 4, at the same place as vertex 2
  std::vector<Triangle> triangles = {{0, 1, 2}, {0, 2, 3}, {1, 2, 4}};
  absl::StatusOr<TriangleMesh> mesh = TriangleMesh::Create(positions, triangles);
  EXPECT_EQ(mesh.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(MessageOf(mesh), AllOf(HasSubstr("face 2"), HasSubstr("zero area")));
}

TEST(TriangleMeshCreateTest, RejectsDuplicateFaceEvenWithOtherOrientation) {
  std::vector<Triangle> triangles = SquareTriangles();
  triangles.push_back({2, 1, 0});
  absl::StatusOr<TriangleMesh> mesh = TriangleMesh::Create(SquarePositions(), triangles);
  EXPECT_EQ(mesh.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(MessageOf(mesh), AllOf(HasSubstr("face 2"), HasSubstr("duplicates face 0")));
}

TEST(TriangleMeshCreateTest, ReportsTheFirstRepeatInFaceOrder) {
  const TriangleMesh grid = analytic::MakeGrid(6, 6, 1.0);
  std::vector<Vec3> positions(grid.positions().begin(), grid.positions().end());
  std::vector<Triangle> triangles(grid.triangles().begin(), grid.triangles().end());
  const std::size_t n = triangles.size();
  // Repeats of three faces, rotated or reversed: the one met first in face order is the repeat
  // of the face with the highest vertices, and another face is repeated twice after it.
  const Triangle late = triangles[n - 1], early = triangles[0], middle = triangles[n / 2];
  triangles.push_back({late[1], late[2], late[0]});        // face n
  triangles.push_back({early[2], early[1], early[0]});     // face n + 1
  triangles.push_back({middle[0], middle[2], middle[1]});  // face n + 2
  triangles.push_back({early[1], early[2], early[0]});     // face n + 3
  absl::StatusOr<TriangleMesh> mesh = TriangleMesh::Create(positions, triangles);
  EXPECT_EQ(mesh.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(MessageOf(mesh), HasSubstr(absl::StrFormat("face %d (%d, %d, %d) duplicates face %d",
                                                         n, late[1], late[2], late[0], n - 1)));
  // Without that one, the reversed copy of face 0 comes first, not its second copy.
  triangles.erase(triangles.begin() + static_cast<std::ptrdiff_t>(n));
  mesh = TriangleMesh::Create(positions, triangles);
  EXPECT_THAT(MessageOf(mesh), HasSubstr(absl::StrFormat("face %d (%d, %d, %d) duplicates face 0",
                                                         n, early[2], early[1], early[0])));
}

TEST(TriangleMeshCreateTest, RejectsNonManifoldEdge) {
  // Three triangles hinged on the edge 0-1.
  const std::vector<Vec3> positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}};
  const std::vector<Triangle> triangles = {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}};
  absl::StatusOr<TriangleMesh> mesh = TriangleMesh::Create(positions, triangles);
  EXPECT_EQ(mesh.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(MessageOf(mesh), AllOf(HasSubstr("edge (0, 1)"), HasSubstr("non-manifold")));
}

TEST(TriangleMeshCreateTest, RejectsNonManifoldVertexWithTwoFans) {
  // Two triangles that touch only at vertex 2 (a bow tie).
  const std::vector<Vec3> positions = {{-1, -1, 0}, {-1, 1, 0}, {0, 0, 0}, {1, -1, 0}, {1, 1, 0}};
  const std::vector<Triangle> triangles = {{0, 2, 1}, {2, 3, 4}};
  absl::StatusOr<TriangleMesh> mesh = TriangleMesh::Create(positions, triangles);
  EXPECT_EQ(mesh.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(MessageOf(mesh), AllOf(HasSubstr("vertex 2"), HasSubstr("non-manifold")));
}

TEST(TriangleMeshCreateTest, RejectsTwoClosedFansSharingAVertex) {
  // Two tetrahedra glued at one apex: every edge is manifold, the apex is not.
  std::vector<Vec3> positions = {{0, 0, 0},  {1, 0, 1},   {-1, 0, 1}, {0, 1, 1},
                                 {1, 0, -1}, {-1, 0, -1}, {0, 1, -1}};
  std::vector<Triangle> triangles = {{0, 1, 2}, {0, 2, 3}, {0, 3, 1}, {1, 3, 2},
                                     {0, 5, 4}, {0, 6, 5}, {0, 4, 6}, {4, 5, 6}};
  absl::StatusOr<TriangleMesh> mesh = TriangleMesh::Create(positions, triangles);
  EXPECT_EQ(mesh.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(MessageOf(mesh), AllOf(HasSubstr("vertex 0"), HasSubstr("non-manifold")));
}

TEST(TriangleMeshCreateTest, AllowsIsolatedVertices) {
  std::vector<Vec3> positions = SquarePositions();
  positions.push_back({5, 5, 5});
  absl::StatusOr<TriangleMesh> mesh = TriangleMesh::Create(positions, SquareTriangles());
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  EXPECT_EQ(mesh->num_vertices(), 5u);
  EXPECT_TRUE(mesh->vertex_corners(4).empty());
  EXPECT_FALSE(mesh->is_boundary_vertex(4));
}

// Squared lengths and areas of coordinates past about 1e77 overflow to +inf (and at 1e153 the
// marches lose reachable vertices): such coordinates are refused, naming the vertex.
TEST(TriangleMeshCreateTest, RejectsCoordinatesWhoseSquaresWouldOverflowNamingTheVertex) {
  for (double scale : {1e78, 1e153, -1e200}) {
    std::vector<Vec3> positions = SquarePositions();
    positions[2] = {scale, 1, 0};
    absl::StatusOr<TriangleMesh> mesh = TriangleMesh::Create(positions, SquareTriangles());
    EXPECT_EQ(mesh.status().code(), absl::StatusCode::kInvalidArgument) << scale;
    EXPECT_THAT(MessageOf(mesh), AllOf(HasSubstr("vertex 2"), HasSubstr("too large"),
                                       HasSubstr(absl::StrFormat("%g", kMaxCoordinateMagnitude))))
        << scale;
  }
  // The largest accepted magnitude gives finite lengths and areas.
  std::vector<Vec3> positions = SquarePositions();
  for (Vec3& p : positions) p = kMaxCoordinateMagnitude * p;
  absl::StatusOr<TriangleMesh> largest = TriangleMesh::Create(positions, SquareTriangles());
  ASSERT_TRUE(largest.ok()) << largest.status();
  EXPECT_TRUE(std::isfinite(largest->edge_length(TriangleMesh::halfedge(0, 2))));
}

// A well-shaped triangle is no less well-shaped when it is tiny or huge: neither overflow nor
// underflow of its squared lengths may make it "collinear".
TEST(TriangleMeshCreateTest, AWellShapedFaceIsAcceptedAtEveryScaleItsSquaresCanHold) {
  for (double scale : {1e-70, 1e-30, 1e-9, 1.0, 1e9, 1e30, 1e70}) {
    std::vector<Vec3> positions = SquarePositions();
    for (Vec3& p : positions) p = scale * p;
    absl::StatusOr<TriangleMesh> mesh = TriangleMesh::Create(positions, SquareTriangles());
    EXPECT_TRUE(mesh.ok()) << scale << ": " << mesh.status();
  }
}

// Edges too short to square without underflow are refused for what they are, not as collinear.
TEST(TriangleMeshCreateTest, RejectsEdgesTooShortToSquareWithoutCallingThemCollinear) {
  for (double scale : {1e-80, 1e-160, 1e-300}) {
    std::vector<Vec3> positions = SquarePositions();
    for (Vec3& p : positions) p = scale * p;
    absl::StatusOr<TriangleMesh> mesh = TriangleMesh::Create(positions, SquareTriangles());
    EXPECT_EQ(mesh.status().code(), absl::StatusCode::kInvalidArgument) << scale;
    EXPECT_THAT(MessageOf(mesh), AllOf(HasSubstr("face 0"), HasSubstr("too short"),
                                       ::testing::Not(HasSubstr("collinear"))))
        << scale;
  }
}

TEST(TriangleMeshCreateTest, AllowsSeveralComponents) {
  std::vector<Vec3> positions = SquarePositions();
  std::vector<Triangle> triangles = SquareTriangles();
  for (const Vec3& p : SquarePositions()) positions.push_back(p + Vec3{3, 0, 0});
  triangles.push_back({4, 5, 6});
  triangles.push_back({4, 6, 7});
  absl::StatusOr<TriangleMesh> mesh = TriangleMesh::Create(positions, triangles);
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  EXPECT_EQ(mesh->num_faces(), 4u);
  EXPECT_EQ(mesh->num_edges(), 10u);
}

TEST(TriangleMeshCreateTest, AllowsInconsistentOrientation) {
  std::vector<Triangle> triangles = {{0, 1, 2}, {0, 3, 2}};  // second face flipped
  absl::StatusOr<TriangleMesh> mesh = TriangleMesh::Create(SquarePositions(), triangles);
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  EXPECT_EQ(mesh->num_edges(), 5u);
  const HalfedgeId diagonal = TriangleMesh::halfedge(0, 2);  // 2 -> 0
  ASSERT_NE(mesh->opposite(diagonal), kInvalidIndex);
  EXPECT_EQ(TriangleMesh::face_of(mesh->opposite(diagonal)), 1u);
}

}  // namespace
}  // namespace geodesic

namespace geodesic {
namespace {

TEST(TriangleMeshScaleTest, AVertexOfHugeDegreeBuildsInLinearTime) {
  // A disk fanned around one apex: the apex has 200000 faces. Adjacency is built per vertex in
  // O(degree log degree), so this takes milliseconds (a quadratic search would take minutes and
  // hit the test timeout).
  constexpr int kRim = 200000;
  std::vector<Vec3> positions{{0, 0, 0}};
  std::vector<Triangle> triangles;
  for (int i = 0; i < kRim; ++i) {
    const double angle = 2 * 3.14159265358979323846 * i / kRim;
    positions.push_back({std::cos(angle), std::sin(angle), 0});
    triangles.push_back(
        {0, static_cast<VertexId>(1 + i), static_cast<VertexId>(1 + (i + 1) % kRim)});
  }
  absl::StatusOr<TriangleMesh> mesh = TriangleMesh::Create(positions, triangles);
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  EXPECT_EQ(mesh->vertex_corners(0).size(), static_cast<std::size_t>(kRim));
  EXPECT_FALSE(mesh->is_boundary_vertex(0));
  EXPECT_TRUE(mesh->is_boundary_vertex(1));
  EXPECT_EQ(mesh->num_edges(), 2u * kRim);
}

}  // namespace
}  // namespace geodesic
