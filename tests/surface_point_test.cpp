#include "core/surface_point.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <limits>
#include <string>

#include "tests/analytic_meshes.h"

namespace geodesic {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

std::string MessageOf(const absl::Status& status) { return std::string(status.message()); }

TEST(SurfacePointTest, VertexPoints) {
  const TriangleMesh grid = analytic::MakeGrid(2, 2, 1.0);  // 9 vertices
  EXPECT_TRUE(ValidateSurfacePoint(grid, SurfacePoint::AtVertex(8)).ok());
  EXPECT_EQ(PositionOf(grid, SurfacePoint::AtVertex(8)), (Vec3{1, 1, 0}));
  const absl::Status out_of_range = ValidateSurfacePoint(grid, SurfacePoint::AtVertex(9));
  EXPECT_EQ(out_of_range.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(MessageOf(out_of_range), AllOf(HasSubstr("vertex 9"), HasSubstr("9 vertices")));
}

TEST(SurfacePointTest, FacePointsInterpolateCorners) {
  const TriangleMesh grid = analytic::MakeGrid(1, 1, 2.0);
  const SurfacePoint p = SurfacePoint::InFace(0, {0.5, 0.25, 0.25});
  ASSERT_TRUE(ValidateSurfacePoint(grid, p).ok());
  const Triangle& t = grid.triangle(0);
  const Vec3 expected =
      0.5 * grid.position(t[0]) + 0.25 * grid.position(t[1]) + 0.25 * grid.position(t[2]);
  EXPECT_EQ(PositionOf(grid, p), expected);
  // A corner of the face is the vertex itself.
  EXPECT_EQ(PositionOf(grid, SurfacePoint::InFace(1, {0, 1, 0})),
            grid.position(grid.triangle(1)[1]));
}

TEST(SurfacePointTest, RejectsInvalidFacePoints) {
  const TriangleMesh grid = analytic::MakeGrid(1, 1, 1.0);  // 2 faces
  const absl::Status face = ValidateSurfacePoint(grid, SurfacePoint::InFace(2, {1, 0, 0}));
  EXPECT_EQ(face.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(MessageOf(face), AllOf(HasSubstr("face 2"), HasSubstr("2 faces")));

  const absl::Status negative =
      ValidateSurfacePoint(grid, SurfacePoint::InFace(0, {1.0, -0.25, 0.25}));
  EXPECT_EQ(negative.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(MessageOf(negative), HasSubstr("coordinate 1"));

  const absl::Status nan = ValidateSurfacePoint(
      grid, SurfacePoint::InFace(0, {std::numeric_limits<double>::quiet_NaN(), 0.5, 0.5}));
  EXPECT_EQ(nan.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(MessageOf(nan), HasSubstr("coordinate 0"));

  const absl::Status sum = ValidateSurfacePoint(grid, SurfacePoint::InFace(1, {0.5, 0.5, 0.5}));
  EXPECT_EQ(sum.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(MessageOf(sum), AllOf(HasSubstr("face 1"), HasSubstr("sum to 1.5")));

  // Round-off well inside the 1e-9 tolerance is accepted.
  EXPECT_TRUE(ValidateSurfacePoint(grid, SurfacePoint::InFace(0, {0.1, 0.2, 0.7 + 1e-12})).ok());
}

}  // namespace
}  // namespace geodesic
