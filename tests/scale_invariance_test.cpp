// Scale invariance, a property test: scaling a mesh by s scales every distance by s (to 1e-9
// relative), for plain fast marching and the open-boundary method, from vertex and face-point
// sources. A tolerance in absolute units would break this at some scale.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "absl/strings/str_format.h"
#include "core/prepared_mesh.h"
#include "gtest/gtest.h"
#include "tests/analytic_meshes.h"

namespace geodesic {
namespace {

constexpr double kRelativeTolerance = 1e-9;

TriangleMesh Scaled(const TriangleMesh& mesh, double scale) {
  std::vector<Vec3> positions;
  positions.reserve(mesh.num_vertices());
  for (const Vec3& p : mesh.positions()) positions.push_back(scale * p);
  absl::StatusOr<TriangleMesh> scaled =
      TriangleMesh::Create(std::move(positions),
                           std::vector<Triangle>(mesh.triangles().begin(), mesh.triangles().end()));
  EXPECT_TRUE(scaled.ok()) << scale << ": " << scaled.status();
  return *std::move(scaled);
}

// A flat grid with two round holes (three boundary loops).
TriangleMesh HoledGrid(int n) {
  absl::StatusOr<analytic::SubMesh> holed =
      analytic::RemoveFacesWhere(analytic::MakeGrid(n, n, 1.0), [](const Vec3& c) {
        const auto in_disk = [&](double x, double y, double r) {
          return (c.x - x) * (c.x - x) + (c.y - y) * (c.y - y) < r * r;
        };
        return in_disk(0.35, 0.5, 0.12) || in_disk(0.7, 0.3, 0.08);
      });
  EXPECT_TRUE(holed.ok()) << holed.status();
  return std::move(holed->mesh);
}

// A sphere with a cap cut off: curved, one hole.
TriangleMesh CappedSphere() {
  absl::StatusOr<analytic::SubMesh> capped = analytic::RemoveFacesWhere(
      analytic::MakeIcosphere(3), [](const Vec3& c) { return c.z > 0.6; });
  EXPECT_TRUE(capped.ok()) << capped.status();
  return std::move(capped->mesh);
}

struct Case {
  std::string name;
  TriangleMesh mesh;
  std::vector<SurfacePoint> sources;
};

std::vector<double> Distances(const PreparedMesh& mesh, const std::vector<SurfacePoint>& sources,
                              DistanceMethod method) {
  DistanceQuery query;
  query.sources = sources;
  query.method = method;
  query.execution.threads = 1;
  absl::StatusOr<DistanceResult> result = mesh.Compute(query);
  EXPECT_TRUE(result.ok()) << result.status();
  return result.ok() ? result->distance : std::vector<double>{};
}

TEST(ScaleInvarianceTest, ScalingTheMeshScalesEveryDistanceByTheSameFactor) {
  std::vector<Case> cases;
  cases.push_back({"holed grid, vertex source", HoledGrid(24), {SurfacePoint::AtVertex(0)}});
  cases.push_back({"holed grid, face-point source",
                   HoledGrid(24),
                   {SurfacePoint::InFace(37, {0.2, 0.3, 0.5})}});
  cases.push_back({"holed grid, face point and vertex",
                   HoledGrid(24),
                   {SurfacePoint::InFace(500, {0.6, 0.1, 0.3}), SurfacePoint::AtVertex(20)}});
  cases.push_back({"unholed grid, face-point source",
                   analytic::MakeGrid(16, 16, 1.0),
                   {SurfacePoint::InFace(100, {0.25, 0.25, 0.5})}});
  cases.push_back({"capped sphere, face-point source",
                   CappedSphere(),
                   {SurfacePoint::InFace(3, {0.3, 0.3, 0.4})}});
  const std::vector<double> scales = {1e-6, 1e-3, 0.1, 3, 7.5, 1e3, 1e6};
  for (const Case& c : cases) {
    const std::shared_ptr<const PreparedMesh> unit = PreparedMesh::Create(Scaled(c.mesh, 1.0));
    for (DistanceMethod method : {DistanceMethod::kFastMarching, DistanceMethod::kOpenBoundary}) {
      const char* method_name = method == DistanceMethod::kFastMarching ? "fmm" : "open-boundary";
      const std::vector<double> reference = Distances(*unit, c.sources, method);
      for (double scale : scales) {
        const std::shared_ptr<const PreparedMesh> scaled =
            PreparedMesh::Create(Scaled(c.mesh, scale));
        const std::vector<double> distance = Distances(*scaled, c.sources, method);
        ASSERT_EQ(distance.size(), reference.size());
        double worst = 0;
        std::size_t worst_vertex = 0;
        for (std::size_t v = 0; v < distance.size(); ++v) {
          if (std::isinf(reference[v]) || std::isinf(distance[v])) {
            EXPECT_EQ(std::isinf(reference[v]), std::isinf(distance[v])) << v;
            continue;
          }
          const double expected = scale * reference[v];
          const double error = std::abs(distance[v] - expected) / std::max(expected, 1e-300 + 0.0);
          if (expected == 0 ? distance[v] != 0 : error > worst) {
            worst = expected == 0 ? 1 : error;
            worst_vertex = v;
          }
        }
        EXPECT_LE(worst, kRelativeTolerance)
            << c.name << ", " << method_name << ", scale " << scale << ": vertex " << worst_vertex
            << " is " << distance[worst_vertex] << " instead of "
            << scale * reference[worst_vertex];
      }
    }
  }
}

}  // namespace
}  // namespace geodesic
