#include "core/polygon_triangulation.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <utility>
#include <vector>

#include "gtest/gtest.h"

namespace geodesic {
namespace {

double PolygonArea(const std::vector<Point2>& polygon) {
  double twice = 0;
  for (std::size_t i = 0; i < polygon.size(); ++i) {
    twice += Orient2({0, 0}, polygon[i], polygon[(i + 1) % polygon.size()]);
  }
  return 0.5 * twice;
}

// A comb: a base strip with `teeth` narrow teeth rising from it, counter-clockwise, every corner
// a grid point, with collinear runs along the base: many reflex corners and many degenerate ones.
std::vector<Point2> Comb(int teeth) {
  std::vector<Point2> polygon;
  for (int x = 0; x <= 2 * teeth; ++x) polygon.push_back({static_cast<double>(x), 0});
  for (int t = teeth - 1; t >= 0; --t) {
    const double right = 2.0 * t + 1.5, left = 2.0 * t + 0.5;
    polygon.push_back({right + (t == teeth - 1 ? 0.5 : 0.0), 1});
    polygon.push_back({right, 5});
    polygon.push_back({left, 5});
    polygon.push_back({left - (t == 0 ? 0.5 : 0.0), 1});
  }
  return polygon;
}

// A band along a sine wave, like a winding slot, counter-clockwise, with `samples` points a side.
std::vector<Point2> WindingBand(int samples) {
  std::vector<Point2> lower, upper;
  for (int i = 0; i <= samples; ++i) {
    const double x = static_cast<double>(i) / samples;
    const double y = 0.2 * std::sin(4 * std::numbers::pi * x);
    lower.push_back({x, y - 0.01});
    upper.push_back({x, y + 0.01});
  }
  std::vector<Point2> polygon = lower;
  for (auto it = upper.rbegin(); it != upper.rend(); ++it) polygon.push_back(*it);
  return polygon;
}

// A triangulation of the polygon covers it exactly once: every triangle turns
// counter-clockwise, the areas add up to the polygon's, every polygon edge is the side of one
// triangle (in its direction) and every other edge of two (one each way).
void ExpectTriangulates(const std::vector<Point2>& points, std::size_t polygon_size,
                        const std::vector<Triangle>& triangles) {
  double area = 0;
  std::map<std::pair<VertexId, VertexId>, int> directed;
  for (const Triangle& t : triangles) {
    const double twice = Orient2(points[t[0]], points[t[1]], points[t[2]]);
    ASSERT_GT(twice, 0) << t[0] << " " << t[1] << " " << t[2];
    area += 0.5 * twice;
    for (int k = 0; k < 3; ++k) ++directed[{t[k], t[(k + 1) % 3]}];
  }
  const std::vector<Point2> polygon(points.begin(), points.begin() + polygon_size);
  EXPECT_NEAR(area, PolygonArea(polygon), 1e-9 * PolygonArea(polygon));
  for (const auto& [edge, count] : directed) {
    ASSERT_EQ(count, 1) << edge.first << " -> " << edge.second;
    const auto [a, b] = edge;
    const bool polygon_edge = a < polygon_size && b < polygon_size && (b == (a + 1) % polygon_size);
    EXPECT_EQ(directed.count({b, a}), polygon_edge ? 0u : 1u) << a << " -> " << b;
  }
  for (std::size_t i = 0; i < polygon_size; ++i) {
    EXPECT_EQ(
        directed.count({static_cast<VertexId>(i), static_cast<VertexId>((i + 1) % polygon_size)}),
        1u);
  }
}

TEST(PolygonTriangulationTest, TellsSimplePolygonsFromOthers) {
  EXPECT_TRUE(IsSimplePolygon(std::vector<Point2>{{0, 0}, {1, 0}, {1, 1}, {0, 1}}));
  EXPECT_TRUE(IsSimplePolygon(Comb(6)));
  EXPECT_TRUE(IsSimplePolygon(WindingBand(200)));
  EXPECT_FALSE(IsSimplePolygon(std::vector<Point2>{{0, 0}, {1, 1}, {1, 0}, {0, 1}}));  // bow tie
  EXPECT_FALSE(IsSimplePolygon(std::vector<Point2>{{0, 0}, {1, 0}, {1, 1}, {1, 0}, {0, 1}}));
  // A point on another edge, and a run folding back along itself.
  EXPECT_FALSE(IsSimplePolygon(std::vector<Point2>{{0, 0}, {2, 0}, {2, 2}, {1, 0}, {0, 2}}));
  EXPECT_FALSE(IsSimplePolygon(std::vector<Point2>{{0, 0}, {2, 0}, {1, 0}, {1, 1}}));
  EXPECT_FALSE(IsSimplePolygon(std::vector<Point2>{{0, 0}, {1, 0}}));
  EXPECT_FALSE(IsSimplePolygon(std::vector<Point2>{{0, 0}, {1, 0}, {NAN, 1}}));
}

TEST(PolygonTriangulationTest, EarClippingCoversCombsAndWindingBands) {
  for (const std::vector<Point2>& polygon : {Comb(8), WindingBand(500)}) {
    absl::StatusOr<std::vector<Triangle>> triangles = TriangulateSimplePolygon(polygon);
    ASSERT_TRUE(triangles.ok()) << triangles.status();
    EXPECT_EQ(triangles->size(), polygon.size() - 2);
    ExpectTriangulates(polygon, polygon.size(), *triangles);
  }
}

TEST(PolygonTriangulationTest, RefusesWhatItCannotTriangulate) {
  std::vector<Point2> clockwise = Comb(3);
  std::reverse(clockwise.begin(), clockwise.end());
  EXPECT_EQ(TriangulateSimplePolygon(clockwise).status().code(),
            absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(
      TriangulateSimplePolygon(std::vector<Point2>{{0, 0}, {1, 1}, {1, 0}, {0, 1}}).status().code(),
      absl::StatusCode::kFailedPrecondition);
  ExecutionContext cancelled;
  cancelled.cancel = [] { return true; };
  EXPECT_EQ(TriangulateSimplePolygon(Comb(3), cancelled).status().code(),
            absl::StatusCode::kCancelled);
}

TEST(PolygonTriangulationTest, RefinementReachesTheSpacingAndIsDelaunay) {
  const std::vector<Point2> polygon = WindingBand(100);
  absl::StatusOr<std::vector<Triangle>> ears = TriangulateSimplePolygon(polygon);
  ASSERT_TRUE(ears.ok());
  const double spacing = 0.01;
  const std::vector<double> spacings(polygon.size(), spacing);
  PolygonRefinementOptions options;
  options.max_points = 100000;
  absl::StatusOr<PlanarTriangulation> refined =
      RefinePolygonTriangulation(polygon, *ears, spacings, options);
  ASSERT_TRUE(refined.ok()) << refined.status();
  ASSERT_GT(refined->points.size(), polygon.size());
  for (std::size_t i = 0; i < polygon.size(); ++i) {
    EXPECT_EQ(refined->points[i].x, polygon[i].x);
    EXPECT_EQ(refined->points[i].y, polygon[i].y);
  }
  ExpectTriangulates(refined->points, polygon.size(), refined->triangles);
  // Dense: no edge much longer than the spacing. Delaunay: no point inside the circle of a
  // triangle across an inner edge.
  std::map<std::pair<VertexId, VertexId>, VertexId> apex;
  for (const Triangle& t : refined->triangles) {
    for (int k = 0; k < 3; ++k) {
      const Point2 &a = refined->points[t[k]], &b = refined->points[t[(k + 1) % 3]];
      EXPECT_LT(std::hypot(a.x - b.x, a.y - b.y), 3 * spacing);
      apex[{t[k], t[(k + 1) % 3]}] = t[(k + 2) % 3];
    }
  }
  for (const auto& [edge, c] : apex) {
    auto across = apex.find({edge.second, edge.first});
    if (across == apex.end()) continue;
    const Point2 &a = refined->points[edge.first], &b = refined->points[edge.second];
    const Point2 &p = refined->points[c], &d = refined->points[across->second];
    const double ax = a.x - d.x, ay = a.y - d.y, bx = b.x - d.x, by = b.y - d.y;
    const double cx = p.x - d.x, cy = p.y - d.y;
    const double in_circle = (ax * ax + ay * ay) * (bx * cy - cx * by) -
                             (bx * bx + by * by) * (ax * cy - cx * ay) +
                             (cx * cx + cy * cy) * (ax * by - bx * ay);
    EXPECT_LE(in_circle, 1e-15) << edge.first << " " << edge.second;
  }
}

TEST(PolygonTriangulationTest, ABudgetCoarsensInwardOrRefuses) {
  const std::vector<Point2> square = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  const std::vector<double> spacings(4, 0.05);
  auto refine = [&](std::size_t max_points) {
    PolygonRefinementOptions options;
    options.max_points = max_points;
    return RefinePolygonTriangulation(square, *TriangulateSimplePolygon(square), spacings, options);
  };
  absl::StatusOr<PlanarTriangulation> free = refine(1000000);
  ASSERT_TRUE(free.ok());
  const std::size_t wanted = free->points.size();
  absl::StatusOr<PlanarTriangulation> tight = refine(wanted / 2);
  ASSERT_TRUE(tight.ok()) << tight.status();
  EXPECT_LE(tight->points.size(), wanted / 2);
  EXPECT_GT(tight->points.size(), 4u);
  ExpectTriangulates(tight->points, 4, tight->triangles);
  EXPECT_EQ(refine(8).status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_EQ(refine(3).status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_EQ(RefinePolygonTriangulation(square, *TriangulateSimplePolygon(square),
                                       std::vector<double>{0.1, 0.1, 0, 0.1})
                .status()
                .code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(PolygonTriangulationTest, PointsKeptApartAreNeverJoinedByAnInnerEdge) {
  // A hexagon, too small to refine: its triangulation joins corners by inner edges; keeping the
  // ends of one of them apart splits it at its midpoint.
  std::vector<Point2> hexagon;
  for (int k = 0; k < 6; ++k) {
    hexagon.push_back({std::cos(k * std::numbers::pi / 3), std::sin(k * std::numbers::pi / 3)});
  }
  const std::vector<double> spacings(6, 10.0);
  absl::StatusOr<PlanarTriangulation> plain =
      RefinePolygonTriangulation(hexagon, *TriangulateSimplePolygon(hexagon), spacings);
  ASSERT_TRUE(plain.ok());
  ASSERT_EQ(plain->points.size(), 6u);
  std::pair<VertexId, VertexId> inner{0, 0};
  for (const Triangle& t : plain->triangles) {
    for (int k = 0; k < 3; ++k) {
      const VertexId a = t[k], b = t[(k + 1) % 3];
      if (b != (a + 1) % 6 && a != (b + 1) % 6) inner = {a, b};
    }
  }
  ASSERT_NE(inner.first, inner.second);
  PolygonRefinementOptions options;
  options.keep_apart = [&](VertexId a, VertexId b) {
    return (a == inner.first && b == inner.second) || (a == inner.second && b == inner.first);
  };
  absl::StatusOr<PlanarTriangulation> refined =
      RefinePolygonTriangulation(hexagon, *TriangulateSimplePolygon(hexagon), spacings, options);
  ASSERT_TRUE(refined.ok());
  ExpectTriangulates(refined->points, 6, refined->triangles);
  ASSERT_EQ(refined->points.size(), 7u);
  EXPECT_NEAR(refined->points[6].x, 0.5 * (hexagon[inner.first].x + hexagon[inner.second].x),
              1e-15);
  for (const Triangle& t : refined->triangles) {
    for (int k = 0; k < 3; ++k) EXPECT_FALSE(options.keep_apart(t[k], t[(k + 1) % 3]));
  }
}

}  // namespace
}  // namespace geodesic
