#include "core/hole_model.h"

#include <algorithm>
#include <cmath>

#include "core/boundary_analysis.h"
#include "core/hole_fill.h"
#include "gtest/gtest.h"
#include "tests/analytic_meshes.h"

namespace geodesic {
namespace {

// A round hole of angular radius 0.4 on the unit icosphere.
analytic::SubMesh SphereWithOneHole(int subdivisions) {
  const TriangleMesh sphere = analytic::MakeIcosphere(subdivisions);
  const Vec3 centre{0.0, 0.6, 0.8};
  absl::StatusOr<analytic::SubMesh> holed = analytic::RemoveFacesWhere(sphere, [&](const Vec3& c) {
    return std::acos(std::clamp(Dot(c, centre) / Norm(c), -1.0, 1.0)) < 0.4;
  });
  EXPECT_TRUE(holed.ok()) << holed.status();
  return *std::move(holed);
}

// The model of the mesh's one boundary loop (`mesh` must outlive it).
HoleModel OnlyHoleOf(const TriangleMesh& mesh) {
  const MeshAnalysis analysis = AnalyzeMesh(mesh);
  EXPECT_EQ(analysis.boundary_loops.size(), 1u);
  return HoleModel(mesh, analysis.boundary_loops.at(0));
}

TEST(HoleModelTest, TabulatedDefaultModelEqualsItsDefinitionBitForBit) {
  const analytic::SubMesh holed = SphereWithOneHole(5);
  const HoleModel hole = OnlyHoleOf(holed.mesh);
  ASSERT_TRUE(hole.usable());
  const std::size_t n = hole.vertices().size();
  ASSERT_GT(n, 20u);
  for (std::size_t i = 0; i < n; ++i) {
    EXPECT_EQ(hole.PositionOf(hole.vertices()[i]), i);
    for (std::size_t j = 0; j < n; ++j) {
      const double conservative = hole.PatchDistance(i, j, PatchModel::kConservative);
      const double defined = std::max(hole.PatchDistance(i, j, PatchModel::kIntrinsicCap),
                                      hole.PatchDistance(i, j, PatchModel::kTangentHinge));
      ASSERT_EQ(conservative, defined) << i << ", " << j;
      // No path across the patch is shorter than the straight line.
      const double chord = Distance(holed.mesh.position(hole.vertices()[i]),
                                    holed.mesh.position(hole.vertices()[j]));
      ASSERT_GE(conservative, chord * (1 - 1e-12)) << i << ", " << j;
    }
  }
  // The table is part of the model's memory (n^2 doubles).
  EXPECT_GE(hole.memory_bytes(), n * n * sizeof(double));
}

TEST(HoleModelTest, CrossingTheCapOfASphereIsCloseToTheGreatCircle) {
  // Antipodal rim points of a cap of angular radius 0.4 on the unit sphere are 0.8 apart along
  // the great circle through the cap's centre.
  const analytic::SubMesh holed = SphereWithOneHole(6);
  const HoleModel hole = OnlyHoleOf(holed.mesh);
  ASSERT_TRUE(hole.usable());
  const std::size_t n = hole.vertices().size();
  double widest = 0;
  std::size_t wi = 0, wj = 0;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < n; ++j) {
      const double d = Distance(holed.mesh.position(hole.vertices()[i]),
                                holed.mesh.position(hole.vertices()[j]));
      if (d > widest) widest = d, wi = i, wj = j;
    }
  }
  // The mesh's rim is a jagged polygon near angle 0.4; the arc it spans is 2 asin(chord / 2).
  const double great_circle = 2 * std::asin(widest / 2);
  EXPECT_NEAR(hole.PatchDistance(wi, wj, PatchModel::kNormalArc), great_circle,
              0.02 * great_circle);
  // The default model is conservative: never below the arc, and above the truth here by the
  // cap's intrinsic estimate of a jagged rim (measured 6.1 % over on this mesh).
  const double conservative = hole.PatchDistance(wi, wj, PatchModel::kConservative);
  EXPECT_GE(conservative, hole.PatchDistance(wi, wj, PatchModel::kNormalArc));
  EXPECT_LT(conservative, 1.1 * great_circle);
}

TEST(HoleModelTest, FairedFillCrossesTheSphereCapAlongTheGreatCircle) {
  const analytic::SubMesh holed = SphereWithOneHole(6);
  const HoleModel hole = OnlyHoleOf(holed.mesh);
  ASSERT_TRUE(hole.usable());
  const std::size_t n = hole.vertices().size();
  double worst = 0, sum = 0;
  std::size_t pairs = 0;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < n; ++j) {
      const double fill = hole.PatchDistance(i, j, PatchModel::kFairedFill);
      ASSERT_EQ(fill, hole.PatchDistance(j, i, PatchModel::kFairedFill)) << i << ", " << j;
      const double chord = Distance(holed.mesh.position(hole.vertices()[i]),
                                    holed.mesh.position(hole.vertices()[j]));
      ASSERT_GE(fill, chord * (1 - 1e-12)) << i << ", " << j;
      // Pairs at least a quarter of the loop apart, whose shortest path crosses the cap (nearby
      // rim vertices are joined along the jagged rim, not by the great circle).
      if (!AcrossTheLoop(i, j, n)) continue;
      // Rim vertices lie on the unit sphere: their great-circle distance is 2 asin(chord / 2).
      const double great_circle = 2 * std::asin(chord / 2);
      const double error = std::abs(fill - great_circle) / great_circle;
      worst = std::max(worst, error);
      sum += error;
      ++pairs;
    }
  }
  EXPECT_LT(sum / pairs, 0.008);  // measured 0.50 %
  EXPECT_LT(worst, 0.03);         // measured 1.8 %
  // On a smooth sphere the calibration beside the hole finds (almost) nothing to correct.
  EXPECT_GE(hole.fill_stretch(), 1.0);
  EXPECT_LT(hole.fill_stretch(), 1.01);  // measured 1.0035
  EXPECT_GE(hole.memory_bytes(), n * n * sizeof(double));
}

}  // namespace
}  // namespace geodesic
