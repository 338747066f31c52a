// Target queries (core/distance_query.h): the values at the targets are the full field's, bit
// for bit, whether the reference march stopped early or not; the march does stop early where
// that is exact, and never where it is not.
#include <cmath>
#include <memory>
#include <vector>

#include "core/distance_query.h"
#include "core/prepared_mesh.h"
#include "gtest/gtest.h"
#include "tests/analytic_meshes.h"

namespace geodesic {
namespace {

using analytic::GridVertex;

std::shared_ptr<const PreparedMesh> HoledGrid() {
  // A 40 x 40 grid with a square hole in the middle.
  absl::StatusOr<analytic::SubMesh> holed = analytic::RemoveFacesWhere(
      analytic::MakeGrid(40, 40, 1.0),
      [](const Vec3& c) { return std::abs(c.x - 0.5) < 0.15 && std::abs(c.y - 0.5) < 0.15; });
  EXPECT_TRUE(holed.ok()) << holed.status();
  return PreparedMesh::Create(std::move(holed->mesh));
}

// Vertex targets near and far from the source, and face points (one with a zero weight).
std::vector<SurfacePoint> SomeTargets(const TriangleMesh& mesh) {
  return {SurfacePoint::AtVertex(1),
          SurfacePoint::AtVertex(mesh.num_vertices() - 1),
          SurfacePoint::AtVertex(mesh.num_vertices() / 2),
          SurfacePoint::InFace(3, {0.2, 0.3, 0.5}),
          SurfacePoint::InFace(mesh.num_faces() - 1, {0.0, 0.25, 0.75}),
          SurfacePoint::AtVertex(1)};
}

void ExpectTargetsMatchFullField(const PreparedMesh& mesh, const DistanceOptions& options) {
  const std::vector<SurfacePoint> sources = {SurfacePoint::AtVertex(0)};
  const std::vector<SurfacePoint> targets = SomeTargets(mesh.mesh());
  absl::StatusOr<DistanceAnswer> full = AnswerDistanceQuery(mesh, sources, options);
  ASSERT_TRUE(full.ok()) << full.status();
  absl::StatusOr<DistanceAnswer> at_targets =
      AnswerDistanceQuery(mesh, sources, options, {}, targets);
  ASSERT_TRUE(at_targets.ok()) << at_targets.status();
  ASSERT_EQ(at_targets->distance().size(), targets.size());
  ASSERT_EQ(at_targets->shadow().size(), targets.size());
  std::size_t unreached = 0;
  for (std::size_t i = 0; i < targets.size(); ++i) {
    const double expected = ValueAt(mesh.mesh(), full->distance(), targets[i]);
    EXPECT_TRUE(std::isfinite(expected));
    // Bit for bit: the same doubles, not merely close ones.
    EXPECT_EQ(at_targets->distance()[i], expected) << "target " << i;
    unreached += std::isinf(expected);
  }
  const VertexId v = std::get<VertexId>(targets[1].location);
  EXPECT_EQ(at_targets->shadow()[1], full->shadow()[v]);
  EXPECT_EQ(at_targets->unreached_count, unreached);
}

TEST(TargetQueryTest, ValuesEqualTheFullFieldForEveryMethodAndMesh) {
  const std::shared_ptr<const PreparedMesh> closed =
      PreparedMesh::Create(analytic::MakeIcosphere(4));
  const std::shared_ptr<const PreparedMesh> holed = HoledGrid();
  for (const PreparedMesh* mesh : {closed.get(), holed.get()}) {
    for (DistanceMethod method : {DistanceMethod::kFastMarching, DistanceMethod::kOpenBoundary}) {
      SCOPED_TRACE(::testing::Message() << "boundary " << mesh->mesh().has_boundary() << " method "
                                        << static_cast<int>(method));
      DistanceOptions options;
      options.method = method;
      ExpectTargetsMatchFullField(*mesh, options);
    }
  }
}

TEST(TargetQueryTest, TheMarchStopsEarlyOnlyWhereThatIsExact) {
  const std::shared_ptr<const PreparedMesh> closed =
      PreparedMesh::Create(analytic::MakeIcosphere(4));
  const std::shared_ptr<const PreparedMesh> holed = HoledGrid();
  const std::vector<SurfacePoint> near = {SurfacePoint::AtVertex(GridVertex(40, 1, 1))};
  EXPECT_FALSE(TargetStopVertices(*holed, DistanceMethod::kFastMarching, near).empty());
  EXPECT_TRUE(TargetStopVertices(*holed, DistanceMethod::kOpenBoundary, near).empty());
  EXPECT_FALSE(TargetStopVertices(*closed, DistanceMethod::kOpenBoundary, near).empty());

  // A face point's stop vertices are its corners of nonzero weight.
  const std::vector<SurfacePoint> face = {SurfacePoint::InFace(0, {0.0, 0.5, 0.5})};
  const std::vector<VertexId> stop =
      TargetStopVertices(*closed, DistanceMethod::kFastMarching, face);
  ASSERT_EQ(stop.size(), 2u);
  EXPECT_EQ(stop[0], closed->mesh().triangle(0)[1]);
  EXPECT_EQ(stop[1], closed->mesh().triangle(0)[2]);

  // Stopped at a target next to the source, the reference leaves most of the mesh unreached.
  const std::vector<SurfacePoint> sources = {SurfacePoint::AtVertex(0)};
  const std::vector<VertexId> near_stop =
      TargetStopVertices(*holed, DistanceMethod::kFastMarching, near);
  absl::StatusOr<DistanceField> stopped =
      ComputeReferenceField(*holed, sources, kInfinity, {}, near_stop);
  ASSERT_TRUE(stopped.ok()) << stopped.status();
  EXPECT_GT(stopped->unreached_count, holed->mesh().num_vertices() / 2);
}

TEST(TargetQueryTest, TargetsBeyondMaxDistanceOrOffTheMeshAreHandled) {
  const std::shared_ptr<const PreparedMesh> mesh = HoledGrid();
  const std::vector<SurfacePoint> sources = {SurfacePoint::AtVertex(0)};
  DistanceOptions options;
  options.method = DistanceMethod::kFastMarching;
  options.max_distance = 0.2;
  const std::vector<SurfacePoint> targets = {
      SurfacePoint::AtVertex(mesh->mesh().num_vertices() - 1), SurfacePoint::AtVertex(1)};
  absl::StatusOr<DistanceAnswer> answer = AnswerDistanceQuery(*mesh, sources, options, {}, targets);
  ASSERT_TRUE(answer.ok()) << answer.status();
  EXPECT_TRUE(std::isinf(answer->distance()[0]));
  EXPECT_TRUE(std::isfinite(answer->distance()[1]));
  EXPECT_EQ(answer->unreached_count, 1u);

  const std::vector<SurfacePoint> bad = {SurfacePoint::AtVertex(1),
                                         SurfacePoint::AtVertex(mesh->mesh().num_vertices())};
  absl::StatusOr<DistanceAnswer> refused = AnswerDistanceQuery(*mesh, sources, options, {}, bad);
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(refused.status().message().find("target 1"), std::string::npos) << refused.status();
}

}  // namespace
}  // namespace geodesic
