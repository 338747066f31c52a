#include "core/error_metrics.h"

#include <gtest/gtest.h>

#include <limits>
#include <vector>

namespace geodesic {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(MeanRelativeErrorTest, SkipsSourcesAndCountsUnreached) {
  const std::vector<double> truth = {0.0, 1.0, 2.0, 4.0, kInf};
  const std::vector<double> estimate = {0.0, 1.1, 1.9, kInf, 3.0};
  const RelativeError e = MeanRelativeError(estimate, truth);
  EXPECT_EQ(e.compared, 2u);           // vertices 1 and 2
  EXPECT_EQ(e.skipped_unreached, 1u);  // vertex 3
  EXPECT_NEAR(e.mean, (0.1 + 0.05) / 2, 1e-15);
  EXPECT_NEAR(e.mean_below, 0.05 / 2, 1e-15);  // only vertex 2 is below its truth
  EXPECT_NEAR(e.max, 0.1, 1e-15);
}

TEST(MeanRelativeErrorTest, MapsThroughOriginalVertices) {
  // The estimate lives on a punched mesh whose vertex i is original vertex map[i].
  const std::vector<double> truth = {0.0, 10.0, 20.0, 30.0};
  const std::vector<double> estimate = {33.0, 20.0};
  const std::vector<VertexId> original = {3, 2};
  const RelativeError e = MeanRelativeError(estimate, truth, original);
  EXPECT_EQ(e.compared, 2u);
  EXPECT_NEAR(e.mean, 0.05, 1e-15);
  EXPECT_NEAR(e.max, 0.1, 1e-15);
}

TEST(MeanRelativeErrorTest, NothingToCompare) {
  const std::vector<double> truth = {0.0};
  const RelativeError e = MeanRelativeError(truth, truth);
  EXPECT_EQ(e.compared, 0u);
  EXPECT_EQ(e.mean, 0.0);
  EXPECT_EQ(e.mean_below, 0.0);
  EXPECT_EQ(e.max, 0.0);
}

}  // namespace
}  // namespace geodesic
