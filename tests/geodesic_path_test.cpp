// Geodesic paths (core/geodesic_path.h): known answers on analytic meshes (a straight line on
// a plane, great circles on a sphere), across a hole with the hole-aware field and around it
// with plain FMM, and the bad-input rules.
#include "core/geodesic_path.h"

#include <cmath>
#include <memory>
#include <numbers>
#include <vector>

#include "core/mesh_io.h"
#include "core/prepared_mesh.h"
#include "core/surface_point.h"
#include "gtest/gtest.h"
#include "tests/analytic_meshes.h"

namespace geodesic {
namespace {

using analytic::GridVertex;

DistanceOptions Fmm() {
  DistanceOptions options;
  options.method = DistanceMethod::kFastMarching;
  return options;
}

// Every point lies on the face it names (valid barycentric coordinates there, the position
// they give), and consecutive points are joined within one face, which the length adds up.
void ExpectPointsOnFaces(const TriangleMesh& mesh, const GeodesicPath& path,
                         bool may_cross_holes = false) {
  ASSERT_FALSE(path.points.empty());
  for (std::size_t i = 0; i < path.points.size(); ++i) {
    const PathPoint& p = path.points[i];
    if (p.face >= mesh.num_faces()) {
      EXPECT_TRUE(may_cross_holes) << "point " << i << " is off the mesh";
      EXPECT_TRUE(p.across_hole || (i + 1 < path.points.size() && path.points[i + 1].across_hole))
          << "point " << i;
      continue;
    }
    EXPECT_TRUE(ValidateSurfacePoint(mesh, SurfacePoint::InFace(p.face, p.barycentric)).ok())
        << "point " << i;
    const Vec3 q = PositionOf(mesh, SurfacePoint::InFace(p.face, p.barycentric));
    EXPECT_LT(Distance(q, p.position), 1e-12) << "point " << i;
  }
}

double PolylineLength(const GeodesicPath& path) {
  double length = 0;
  for (std::size_t i = 1; i < path.points.size(); ++i) {
    length += Distance(path.points[i - 1].position, path.points[i].position);
  }
  return length;
}

TEST(GeodesicPathTest, OnAPlaneThePathIsTheStraightSegment) {
  const auto mesh = PreparedMesh::Create(analytic::MakeGrid(30, 30, 1.0));
  const std::vector<SurfacePoint> sources = {SurfacePoint::AtVertex(GridVertex(30, 2, 3))};
  const std::vector<SurfacePoint> targets = {
      SurfacePoint::AtVertex(GridVertex(30, 27, 25)), SurfacePoint::AtVertex(GridVertex(30, 5, 29)),
      SurfacePoint::InFace(1000, {0.2, 0.3, 0.5}), SurfacePoint::AtVertex(GridVertex(30, 29, 3))};
  for (const DistanceOptions& options : {Fmm(), DistanceOptions{}}) {
    absl::StatusOr<std::vector<GeodesicPath>> paths =
        ComputeGeodesicPaths(*mesh, sources, options, targets);
    ASSERT_TRUE(paths.ok()) << paths.status();
    ASSERT_EQ(paths->size(), targets.size());
    const Vec3 s = PositionOf(mesh->mesh(), sources[0]);
    for (std::size_t i = 0; i < targets.size(); ++i) {
      const GeodesicPath& path = (*paths)[i];
      const Vec3 t = PositionOf(mesh->mesh(), targets[i]);
      const double exact = Distance(s, t);
      ExpectPointsOnFaces(mesh->mesh(), path);
      EXPECT_LT(Distance(path.points.front().position, t), 1e-12);
      EXPECT_LT(Distance(path.points.back().position, s), 1e-12);
      EXPECT_GE(path.length, exact * (1 - 1e-9)) << "target " << i;
      EXPECT_NEAR(path.length, exact, 1e-9 * exact) << "target " << i;
      EXPECT_NEAR(PolylineLength(path), path.length, 1e-12);
      // Straight: every point on the segment from the target to the source.
      for (const PathPoint& p : path.points) {
        EXPECT_NEAR(Distance(t, p.position) + Distance(p.position, s), exact, 1e-9 * exact);
      }
      // The straightening never lengthens the descent, and the field agrees within its error.
      EXPECT_LE(path.length, path.traced_length * (1 + 1e-12));
      EXPECT_NEAR(path.field_value, path.length, 0.01 * exact);
      EXPECT_DOUBLE_EQ(path.across_hole_length, 0);
    }
  }
}

TEST(GeodesicPathTest, OnASphereThePathIsAGreatCircleArc) {
  const auto mesh = PreparedMesh::Create(analytic::MakeIcosphere(4));
  const TriangleMesh& m = mesh->mesh();
  const std::vector<SurfacePoint> sources = {SurfacePoint::AtVertex(0)};
  std::vector<SurfacePoint> targets;
  for (VertexId v = 7; v < m.num_vertices(); v += 97) targets.push_back(SurfacePoint::AtVertex(v));
  absl::StatusOr<std::vector<GeodesicPath>> paths =
      ComputeGeodesicPaths(*mesh, sources, Fmm(), targets);
  ASSERT_TRUE(paths.ok()) << paths.status();
  const Vec3 s = m.position(0);
  for (std::size_t i = 0; i < targets.size(); ++i) {
    const GeodesicPath& path = (*paths)[i];
    const Vec3 t = PositionOf(m, targets[i]);
    // The arc on the unit sphere; the inscribed mesh is shorter than the sphere, by at most
    // the chord-to-arc ratio of its edges (about 0.1 % at 4 subdivisions).
    const double arc = std::acos(std::clamp(Dot(s, t), -1.0, 1.0));
    ExpectPointsOnFaces(m, path);
    EXPECT_LE(path.length, arc * (1 + 1e-9)) << "target " << i;
    EXPECT_GE(path.length, arc * 0.995) << "target " << i;
    EXPECT_LE(path.length, path.traced_length * (1 + 1e-12));
    // The path and the field agree within the field's own error (which grows towards the
    // antipode) and the mesh's shortfall.
    EXPECT_LE(std::abs(path.field_value - path.length),
              std::abs(path.field_value - arc) + 0.002 * arc)
        << "target " << i;
  }
}

TEST(GeodesicPathTest, SeveralSourcesEachPathEndsAtTheNearest) {
  const auto mesh = PreparedMesh::Create(analytic::MakeGrid(20, 20, 1.0));
  const std::vector<SurfacePoint> sources = {SurfacePoint::AtVertex(GridVertex(20, 1, 1)),
                                             SurfacePoint::InFace(700, {0.5, 0.25, 0.25})};
  const std::vector<SurfacePoint> targets = {SurfacePoint::AtVertex(GridVertex(20, 3, 2)),
                                             SurfacePoint::AtVertex(GridVertex(20, 18, 19))};
  absl::StatusOr<std::vector<GeodesicPath>> paths =
      ComputeGeodesicPaths(*mesh, sources, Fmm(), targets);
  ASSERT_TRUE(paths.ok()) << paths.status();
  for (std::size_t i = 0; i < targets.size(); ++i) {
    const Vec3 t = PositionOf(mesh->mesh(), targets[i]);
    const double d0 = Distance(t, PositionOf(mesh->mesh(), sources[0]));
    const double d1 = Distance(t, PositionOf(mesh->mesh(), sources[1]));
    EXPECT_EQ((*paths)[i].source, d0 < d1 ? 0u : 1u) << "target " << i;
    EXPECT_NEAR((*paths)[i].length, std::min(d0, d1), 1e-9);
  }
}

TEST(GeodesicPathTest, AcrossAHoleTheHoleAwarePathCrossesItsFill) {
  // A flat 40 x 40 grid with a round hole in the middle; source and target on either side.
  absl::StatusOr<analytic::SubMesh> holed = analytic::RemoveFacesWhere(
      analytic::MakeGrid(40, 40, 1.0),
      [](const Vec3& c) { return std::hypot(c.x - 0.5, c.y - 0.5) < 0.2; });
  ASSERT_TRUE(holed.ok()) << holed.status();
  const auto mesh = PreparedMesh::Create(std::move(holed->mesh));
  const std::vector<SurfacePoint> sources = {
      SurfacePoint::AtVertex(holed->new_vertex[GridVertex(40, 4, 20)])};
  const std::vector<SurfacePoint> targets = {
      SurfacePoint::AtVertex(holed->new_vertex[GridVertex(40, 36, 20)])};
  const double straight = 0.8;
  // Around the hole: two tangents and the arc between them.
  const double r = 0.2, half = 0.4;
  const double around =
      2 * std::sqrt(half * half - r * r) + r * (std::numbers::pi - 2 * std::acos(r / half));

  absl::StatusOr<std::vector<GeodesicPath>> fmm =
      ComputeGeodesicPaths(*mesh, sources, Fmm(), targets);
  ASSERT_TRUE(fmm.ok()) << fmm.status();
  const GeodesicPath& detour = (*fmm)[0];
  ExpectPointsOnFaces(mesh->mesh(), detour);
  EXPECT_DOUBLE_EQ(detour.across_hole_length, 0);
  // The polygonal rim lies inside the circle, so the detour can be a little shorter than
  // around the disc, never than the straight line.
  EXPECT_GT(detour.length, 0.97 * around);
  EXPECT_LT(detour.length, 1.01 * around);

  absl::StatusOr<std::vector<GeodesicPath>> across =
      ComputeGeodesicPaths(*mesh, sources, DistanceOptions{}, targets);
  ASSERT_TRUE(across.ok()) << across.status();
  const GeodesicPath& path = (*across)[0];
  ExpectPointsOnFaces(mesh->mesh(), path, /*may_cross_holes=*/true);
  EXPECT_GT(path.across_hole_length, 0.3);
  EXPECT_LT(path.length, detour.length * 0.97);
  EXPECT_GE(path.length, straight * (1 - 1e-9));
  // The fill of a flat hole is flat: the crossing points lie in the plane, on the way across.
  bool crossed = false;
  for (const PathPoint& p : path.points) {
    crossed |= p.across_hole;
    EXPECT_NEAR(p.position.z, 0, 1e-9);
    if (p.across_hole) {
      EXPECT_GE(p.face, mesh->mesh().num_faces());
      EXPECT_LT(std::hypot(p.position.x - 0.5, p.position.y - 0.5), r + 0.03);
    }
  }
  EXPECT_TRUE(crossed);
  EXPECT_NEAR(path.field_value, path.length, 0.02 * path.length);
}

TEST(GeodesicPathTest, ATargetAtTheSourceHasAZeroLengthPath) {
  const auto mesh = PreparedMesh::Create(analytic::MakeGrid(10, 10, 1.0));
  const std::vector<SurfacePoint> sources = {SurfacePoint::AtVertex(GridVertex(10, 4, 4)),
                                             SurfacePoint::InFace(30, {0.2, 0.3, 0.5})};
  const std::vector<SurfacePoint> targets = {sources[0], sources[1]};
  absl::StatusOr<std::vector<GeodesicPath>> paths =
      ComputeGeodesicPaths(*mesh, sources, Fmm(), targets);
  ASSERT_TRUE(paths.ok()) << paths.status();
  for (std::size_t i = 0; i < 2; ++i) {
    const GeodesicPath& path = (*paths)[i];
    ASSERT_EQ(path.points.size(), 1u) << "target " << i;
    EXPECT_EQ(path.length, 0);
    EXPECT_EQ(path.source, i);
    EXPECT_LT(Distance(path.points[0].position, PositionOf(mesh->mesh(), sources[i])), 1e-15);
  }
}

TEST(GeodesicPathTest, ATargetInAnotherComponentHasNoPathAndSaysWhy) {
  // Two unit squares side by side, not touching.
  std::vector<Vec3> positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                                 {3, 0, 0}, {4, 0, 0}, {4, 1, 0}, {3, 1, 0}};
  std::vector<Triangle> triangles = {{0, 1, 2}, {0, 2, 3}, {4, 5, 6}, {4, 6, 7}};
  absl::StatusOr<TriangleMesh> two = TriangleMesh::Create(positions, triangles);
  ASSERT_TRUE(two.ok());
  const auto mesh = PreparedMesh::Create(*std::move(two));
  const std::vector<SurfacePoint> sources = {SurfacePoint::AtVertex(0)};
  const std::vector<SurfacePoint> targets = {SurfacePoint::AtVertex(6), SurfacePoint::AtVertex(2)};
  for (const DistanceOptions& options : {Fmm(), DistanceOptions{}}) {
    absl::StatusOr<std::vector<GeodesicPath>> paths =
        ComputeGeodesicPaths(*mesh, sources, options, targets);
    ASSERT_TRUE(paths.ok()) << paths.status();
    EXPECT_TRUE((*paths)[0].points.empty());
    EXPECT_TRUE(std::isinf((*paths)[0].field_value));
    EXPECT_NE((*paths)[0].unreached.find("target 0 is reached from no source"), std::string::npos)
        << (*paths)[0].unreached;
    EXPECT_NEAR((*paths)[1].length, std::sqrt(2.0), 1e-12);
    EXPECT_TRUE((*paths)[1].unreached.empty());
  }
}

TEST(GeodesicPathTest, OutOfRangeTargetsAreRejectedLikeSources) {
  const auto mesh = PreparedMesh::Create(analytic::MakeGrid(4, 4, 1.0));
  const std::vector<SurfacePoint> sources = {SurfacePoint::AtVertex(0)};
  for (const SurfacePoint& bad : {SurfacePoint::AtVertex(25), SurfacePoint::InFace(32, {1, 0, 0}),
                                  SurfacePoint::InFace(0, {0.5, 0.6, -0.1})}) {
    const std::vector<SurfacePoint> targets = {SurfacePoint::AtVertex(3), bad};
    absl::StatusOr<std::vector<GeodesicPath>> paths =
        ComputeGeodesicPaths(*mesh, sources, Fmm(), targets);
    ASSERT_FALSE(paths.ok());
    EXPECT_EQ(paths.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_NE(paths.status().message().find("target 1"), std::string::npos)
        << paths.status().message();
  }
  // A restricted answer has no field to descend.
  const std::vector<SurfacePoint> targets = {SurfacePoint::AtVertex(3)};
  absl::StatusOr<DistanceAnswer> restricted =
      AnswerDistanceQuery(*mesh, sources, Fmm(), {}, targets);
  ASSERT_TRUE(restricted.ok());
  EXPECT_EQ(TraceGeodesicPaths(*mesh, sources, *restricted, targets).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(GeodesicPathTest, ACancelledCallStops) {
  const auto mesh = PreparedMesh::Create(analytic::MakeGrid(10, 10, 1.0));
  const std::vector<SurfacePoint> sources = {SurfacePoint::AtVertex(0)};
  const std::vector<SurfacePoint> targets = {SurfacePoint::AtVertex(50)};
  absl::StatusOr<DistanceAnswer> answer = AnswerDistanceQuery(*mesh, sources, Fmm());
  ASSERT_TRUE(answer.ok());
  GeodesicPathOptions options;
  options.execution.cancel = [] { return true; };
  EXPECT_EQ(TraceGeodesicPaths(*mesh, sources, *answer, targets, options).status().code(),
            absl::StatusCode::kCancelled);
}

// The retrace of paths longer than the field's value (GeodesicPathOptions::retrace_long_paths)
// on the bundled scans, from 24 sources each to 6 targets: it only ever keeps a shorter path,
// never one shorter than the straight segment, with every point on its face; it runs, and
// shortens some paths, on these meshes.
TEST(GeodesicPathTest, RetracedPathsAreNeverLongerAndShortenSome) {
  std::size_t retraced_shorter = 0;
  for (const char* name : {"bunny.obj", "max_planck.obj"}) {
    absl::StatusOr<TriangleMesh> loaded = LoadMesh(std::string(GEODESIC_DATA_DIR) + "/" + name);
    ASSERT_TRUE(loaded.ok()) << loaded.status();
    const auto mesh = PreparedMesh::Create(*std::move(loaded));
    const VertexId n = static_cast<VertexId>(mesh->mesh().num_vertices());
    std::vector<SurfacePoint> targets;
    for (VertexId k = 0; k < 6; ++k) targets.push_back(SurfacePoint::AtVertex((k * 2609 + 17) % n));
    GeodesicPathOptions once;
    once.retrace_long_paths = false;
    for (VertexId s = 0; s < 24; ++s) {
      const std::vector<SurfacePoint> sources = {SurfacePoint::AtVertex((s * 7919 + 3) % n)};
      const absl::StatusOr<std::vector<GeodesicPath>> first =
          ComputeGeodesicPaths(*mesh, sources, Fmm(), targets, once);
      const absl::StatusOr<std::vector<GeodesicPath>> best =
          ComputeGeodesicPaths(*mesh, sources, Fmm(), targets);
      ASSERT_TRUE(first.ok()) << first.status();
      ASSERT_TRUE(best.ok()) << best.status();
      for (std::size_t t = 0; t < targets.size(); ++t) {
        const GeodesicPath& a = (*first)[t];
        const GeodesicPath& b = (*best)[t];
        EXPECT_LE(b.length, a.length) << name << " source " << s << " target " << t;
        const double chord =
            Distance(PositionOf(mesh->mesh(), sources[0]), PositionOf(mesh->mesh(), targets[t]));
        EXPECT_GE(b.length, chord * (1 - 1e-12)) << name << " source " << s << " target " << t;
        EXPECT_NEAR(b.length, PolylineLength(b), 1e-9 * b.length);
        EXPECT_EQ(b.field_value, a.field_value);
        EXPECT_EQ(b.source, a.source);
        if (b.points.size() > 1) {
          ExpectPointsOnFaces(mesh->mesh(), b);
          EXPECT_LT(Distance(b.points.front().position, PositionOf(mesh->mesh(), targets[t])),
                    1e-9);
          EXPECT_LT(Distance(b.points.back().position, PositionOf(mesh->mesh(), sources[0])), 1e-9);
        }
        retraced_shorter += b.length < a.length * (1 - 1e-9);
      }
    }
  }
  EXPECT_GT(retraced_shorter, 0u);
}

}  // namespace
}  // namespace geodesic
