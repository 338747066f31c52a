// Triangulating a hole's outline in the plane it projects to: ear clipping of a simple polygon,
// then Liepa's refinement to a given spacing with Lawson's flips, so the triangles are those of
// the constrained Delaunay triangulation of the outline and the points inserted.
//
// hole_fill.h lays out a fill as concentric rings, which needs a rim that is star-shaped about
// its centre; a winding slot or a C-shaped hole is not, and rings spanning it fold over the
// surface between its bends. Such a rim usually projects to a simple polygon in its best-fit
// plane, and this triangulates it there.
#pragma once

#include <cstddef>
#include <functional>
#include <span>
#include <vector>

#include "absl/status/statusor.h"
#include "core/execution_context.h"
#include "core/triangle_mesh.h"

namespace geodesic {

struct Point2 {
  double x = 0, y = 0;
};

// Twice the signed area of the triangle (a, b, c): positive when it turns counter-clockwise.
double Orient2(const Point2& a, const Point2& b, const Point2& c);

// Whether the closed polygon (each point joined to the next, the last to the first) is simple:
// at least 3 points, no two at the same place, and no two edges meeting except consecutive ones
// at their shared point. Expected time linear in the points (a uniform grid of the edges).
bool IsSimplePolygon(std::span<const Point2> polygon);

// Ear clipping of a simple counter-clockwise polygon: n - 2 triangles of point indices, each
// counter-clockwise with positive area, covering the polygon. FailedPrecondition when the
// polygon is not simple or not counter-clockwise, or when only degenerate ears are left (a run
// of collinear points can leave those); Cancelled when execution.cancel fired.
absl::StatusOr<std::vector<Triangle>> TriangulateSimplePolygon(
    std::span<const Point2> polygon, const ExecutionContext& execution = {});

struct PolygonRefinementOptions {
  // At most this many points in all (the polygon's included). When the spacing asked for would
  // need more, each inserted point's spacing grows over its triangle's by the smallest factor
  // (in steps of 5 %, up to 2) that fits, so the triangles coarsen away from the outline as a
  // ring fill's do; past that, ResourceExhausted.
  std::size_t max_points = 4096;
  // Pairs of polygon points that no inner edge may join (for a hole's fill: rim vertices the
  // surface around already joins by an edge, which a fill's edge would make non-manifold). Such
  // an edge left by the refinement is split at its midpoint. Empty: any pair may be joined.
  std::function<bool(VertexId, VertexId)> keep_apart;
  ExecutionContext execution;  // cancel polled between refinement passes
};

struct PlanarTriangulation {
  std::vector<Point2> points;  // the polygon's first, in order, then the inserted ones
  std::vector<Triangle> triangles;
};

// Liepa ("Filling holes in meshes", SGP 2003, section 3.3) in the plane: a triangle whose
// centroid lies farther than its corners' spacing from each corner (by a factor sqrt 2) is split
// at the centroid, which gets the mean of its corners' spacing, and every edge the split touches
// is flipped until it is locally Delaunay; passes repeat until no triangle splits.
// `triangles` must triangulate the polygon (TriangulateSimplePolygon), `spacing` gives one
// positive length per polygon point. The polygon's edges are never flipped or split.
absl::StatusOr<PlanarTriangulation> RefinePolygonTriangulation(
    std::span<const Point2> polygon, std::vector<Triangle> triangles,
    std::span<const double> spacing, const PolygonRefinementOptions& options = {});

}  // namespace geodesic
