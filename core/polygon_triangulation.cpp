#include "core/polygon_triangulation.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <deque>
#include <numbers>
#include <unordered_map>
#include <utility>

#include "absl/strings/str_format.h"
#include "core/status_macros.h"

namespace geodesic {
namespace {

constexpr char kWhat[] = "polygon triangulation";
// Clipped ears between two polls of the cancel hook.
constexpr std::size_t kEarsPerPoll = 1024;
// Liepa's density factor: a triangle is split when its centroid is farther than spacing / sqrt 2
// from each of its corners.
constexpr double kDensityFactor = std::numbers::sqrt2;
// When the spacing asked for needs more points than allowed, the inserted points' growth over
// their triangle's spacing is raised in these steps, up to the cap.
constexpr double kGrowthStep = 1.05;
constexpr double kMaxGrowth = 2.0;

// A uniform grid over the plane whose cells hold indices (of points or of edges), for the
// neighbourhood queries of the simplicity check and the ear test.
class CellGrid {
 public:
  CellGrid(std::span<const Point2> points, double cell) : cell_(cell) {
    min_x_ = min_y_ = INFINITY;
    for (const Point2& p : points) min_x_ = std::min(min_x_, p.x), min_y_ = std::min(min_y_, p.y);
  }
  // Every cell the box [lo, hi] overlaps.
  template <typename Visit>
  void ForCells(const Point2& lo, const Point2& hi, Visit&& visit) {
    const std::int64_t x0 = Index(lo.x - min_x_), x1 = Index(hi.x - min_x_);
    const std::int64_t y0 = Index(lo.y - min_y_), y1 = Index(hi.y - min_y_);
    for (std::int64_t x = x0; x <= x1; ++x) {
      for (std::int64_t y = y0; y <= y1; ++y) visit(cells_[Key(x, y)]);
    }
  }
  void Insert(const Point2& lo, const Point2& hi, std::size_t item) {
    ForCells(lo, hi, [&](std::vector<std::size_t>& cell) { cell.push_back(item); });
  }
  const std::unordered_map<std::uint64_t, std::vector<std::size_t>>& cells() const {
    return cells_;
  }

 private:
  std::int64_t Index(double offset) const {
    return static_cast<std::int64_t>(std::floor(offset / cell_));
  }
  static std::uint64_t Key(std::int64_t x, std::int64_t y) {
    return (static_cast<std::uint64_t>(x) << 32) ^ static_cast<std::uint64_t>(y & 0xffffffff);
  }
  double cell_;
  double min_x_, min_y_;
  std::unordered_map<std::uint64_t, std::vector<std::size_t>> cells_;
};

Point2 Min(const Point2& a, const Point2& b) { return {std::min(a.x, b.x), std::min(a.y, b.y)}; }
Point2 Max(const Point2& a, const Point2& b) { return {std::max(a.x, b.x), std::max(a.y, b.y)}; }
double Length(const Point2& a, const Point2& b) { return std::hypot(b.x - a.x, b.y - a.y); }

// The grid's cell: about twice the polygon's mean edge, so an edge overlaps a few cells.
double CellSize(std::span<const Point2> polygon) {
  double total = 0;
  for (std::size_t i = 0; i < polygon.size(); ++i) {
    total += Length(polygon[i], polygon[(i + 1) % polygon.size()]);
  }
  return 2 * total / static_cast<double>(polygon.size());
}

// Whether p lies on the closed segment [a, b], given that the three are collinear.
bool WithinBox(const Point2& a, const Point2& b, const Point2& p) {
  return p.x >= std::min(a.x, b.x) && p.x <= std::max(a.x, b.x) && p.y >= std::min(a.y, b.y) &&
         p.y <= std::max(a.y, b.y);
}

// Whether the closed segments [a, b] and [c, d] share a point.
bool SegmentsMeet(const Point2& a, const Point2& b, const Point2& c, const Point2& d) {
  const double o1 = Orient2(a, b, c), o2 = Orient2(a, b, d);
  const double o3 = Orient2(c, d, a), o4 = Orient2(c, d, b);
  if (((o1 > 0 && o2 < 0) || (o1 < 0 && o2 > 0)) && ((o3 > 0 && o4 < 0) || (o3 < 0 && o4 > 0))) {
    return true;
  }
  return (o1 == 0 && WithinBox(a, b, c)) || (o2 == 0 && WithinBox(a, b, d)) ||
         (o3 == 0 && WithinBox(c, d, a)) || (o4 == 0 && WithinBox(c, d, b));
}

// Whether p lies inside or on the counter-clockwise triangle (a, b, c).
bool InClosedTriangle(const Point2& a, const Point2& b, const Point2& c, const Point2& p) {
  return Orient2(a, b, p) >= 0 && Orient2(b, c, p) >= 0 && Orient2(c, a, p) >= 0;
}

// Positive when d lies inside the circle through the counter-clockwise triangle (a, b, c).
double InCircle(const Point2& a, const Point2& b, const Point2& c, const Point2& d) {
  const double ax = a.x - d.x, ay = a.y - d.y, bx = b.x - d.x, by = b.y - d.y;
  const double cx = c.x - d.x, cy = c.y - d.y;
  return (ax * ax + ay * ay) * (bx * cy - cx * by) - (bx * bx + by * by) * (ax * cy - cx * ay) +
         (cx * cx + cy * cy) * (ax * by - bx * ay);
}

// A triangulation with its adjacency as half-edges: half-edge 3t + k runs from corner k of
// triangle t to corner k + 1, and twin[h] is the half-edge across it (-1 on the polygon's edges).
struct HalfedgeTriangulation {
  std::vector<Point2> points;
  std::vector<double> spacing;  // per point
  std::vector<Triangle> triangles;
  std::vector<std::int64_t> twin;

  VertexId From(std::int64_t h) const { return triangles[h / 3][h % 3]; }
  VertexId Apex(std::int64_t h) const { return triangles[h / 3][(h % 3 + 2) % 3]; }
  void Link(std::int64_t a, std::int64_t b) {
    twin[a] = b;
    if (b >= 0) twin[b] = a;
  }

  void BuildTwins() {
    twin.assign(3 * triangles.size(), -1);
    std::unordered_map<std::uint64_t, std::int64_t> by_edge;
    by_edge.reserve(3 * triangles.size());
    auto key = [](VertexId from, VertexId to) {
      return (static_cast<std::uint64_t>(from) << 32) | to;
    };
    for (std::size_t t = 0; t < triangles.size(); ++t) {
      for (int k = 0; k < 3; ++k) {
        const auto h = static_cast<std::int64_t>(3 * t + k);
        const VertexId a = triangles[t][k], b = triangles[t][(k + 1) % 3];
        if (auto it = by_edge.find(key(b, a)); it != by_edge.end()) {
          Link(h, it->second);
        } else {
          by_edge.emplace(key(a, b), h);
        }
      }
    }
  }

  // Flips interior edges until each of those reached from `pending` is locally Delaunay. Four
  // points on one circle could, by rounding, flip back and forth: past a generous number of flips
  // the edges left pending stay as they are.
  void Legalize(std::vector<std::int64_t>& pending) {
    std::size_t flips_left = 64 * triangles.size() + 1024;
    while (!pending.empty() && flips_left > 0) {
      const std::int64_t h = pending.back();
      pending.pop_back();
      const std::int64_t g = twin[h];
      if (g < 0) continue;  // the polygon's edge
      const VertexId a = From(h), b = From(g), c = Apex(h), d = Apex(g);
      if (!(InCircle(points[a], points[b], points[c], points[d]) > 0)) continue;
      // (a, b, c) and (b, a, d) become (c, a, d) and (d, b, c).
      const std::int64_t t = h / 3, u = g / 3;
      const std::int64_t bc = twin[3 * t + (h % 3 + 1) % 3], ca = twin[3 * t + (h % 3 + 2) % 3];
      const std::int64_t ad = twin[3 * u + (g % 3 + 1) % 3], db = twin[3 * u + (g % 3 + 2) % 3];
      --flips_left;
      triangles[t] = {c, a, d};
      triangles[u] = {d, b, c};
      Link(3 * t + 0, ca);
      Link(3 * t + 1, ad);
      Link(3 * t + 2, 3 * u + 2);
      Link(3 * u + 0, db);
      Link(3 * u + 1, bc);
      for (std::int64_t e : {3 * t + 0, 3 * t + 1, 3 * u + 0, 3 * u + 1}) pending.push_back(e);
    }
  }

  // Splits the inner edge h and the two triangles beside it at point p (already appended),
  // without flipping anything after.
  void SplitEdge(std::int64_t h, VertexId p) {
    const std::int64_t g = twin[h];
    const std::int64_t t = h / 3, u = g / 3;
    const VertexId a = From(h), b = From(g), c = Apex(h), d = Apex(g);
    const std::int64_t bc = twin[3 * t + (h % 3 + 1) % 3], ca = twin[3 * t + (h % 3 + 2) % 3];
    const std::int64_t ad = twin[3 * u + (g % 3 + 1) % 3], db = twin[3 * u + (g % 3 + 2) % 3];
    const auto t1 = static_cast<std::int64_t>(triangles.size()), u1 = t1 + 1;
    // (a, b, c) and (b, a, d) become (a, p, c), (p, b, c), (b, p, d) and (p, a, d).
    triangles[t] = {a, p, c};
    triangles[u] = {b, p, d};
    triangles.push_back({p, b, c});
    triangles.push_back({p, a, d});
    twin.resize(3 * triangles.size(), -1);
    Link(3 * t + 0, 3 * u1 + 0);  // a -> p against p -> a
    Link(3 * t + 1, 3 * t1 + 2);  // p -> c against c -> p
    Link(3 * t + 2, ca);
    Link(3 * t1 + 0, 3 * u + 0);  // p -> b against b -> p
    Link(3 * t1 + 1, bc);
    Link(3 * u + 1, 3 * u1 + 2);  // p -> d against d -> p
    Link(3 * u + 2, db);
    Link(3 * u1 + 1, ad);
  }

  // Splits triangle t at point p (already appended) and legalizes the three edges around it.
  void Split(std::size_t t, VertexId p, std::vector<std::int64_t>& pending) {
    const auto [a, b, c] = triangles[t];
    const std::int64_t ab = twin[3 * t], bc = twin[3 * t + 1], ca = twin[3 * t + 2];
    const auto t1 = static_cast<std::int64_t>(triangles.size()), t2 = t1 + 1;
    const auto t0 = static_cast<std::int64_t>(t);
    triangles[t] = {a, b, p};
    triangles.push_back({b, c, p});
    triangles.push_back({c, a, p});
    twin.resize(3 * triangles.size(), -1);
    Link(3 * t0, ab);
    Link(3 * t0 + 1, 3 * t1 + 2);
    Link(3 * t0 + 2, 3 * t2 + 1);
    Link(3 * t1, bc);
    Link(3 * t1 + 1, 3 * t2 + 2);
    Link(3 * t2, ca);
    for (std::int64_t e : {3 * t0, 3 * t1, 3 * t2}) pending.push_back(e);
    Legalize(pending);
  }
};

}  // namespace

double Orient2(const Point2& a, const Point2& b, const Point2& c) {
  return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
}

bool IsSimplePolygon(std::span<const Point2> polygon) {
  const std::size_t n = polygon.size();
  if (n < 3) return false;
  for (const Point2& p : polygon) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) return false;
  }
  for (std::size_t i = 0; i < n; ++i) {
    const Point2 &a = polygon[i], &b = polygon[(i + 1) % n], &c = polygon[(i + 2) % n];
    if (a.x == b.x && a.y == b.y) return false;  // a zero-length edge
    // Two consecutive edges meet only at their shared point: not folded back along each other.
    if (n > 3 && Orient2(a, b, c) == 0 &&
        (a.x - b.x) * (c.x - b.x) + (a.y - b.y) * (c.y - b.y) > 0) {
      return false;
    }
  }
  const double cell = CellSize(polygon);
  if (!(cell > 0)) return false;
  CellGrid grid(polygon, cell);
  for (std::size_t i = 0; i < n; ++i) {
    const Point2 &a = polygon[i], &b = polygon[(i + 1) % n];
    grid.Insert(Min(a, b), Max(a, b), i);
  }
  for (const auto& [key, edges] : grid.cells()) {
    for (std::size_t x = 0; x < edges.size(); ++x) {
      for (std::size_t y = x + 1; y < edges.size(); ++y) {
        const std::size_t i = edges[x], j = edges[y];
        const std::size_t apart = i < j ? j - i : i - j;
        if (apart == 1 || apart == n - 1) continue;  // neighbours: checked above
        if (SegmentsMeet(polygon[i], polygon[(i + 1) % n], polygon[j], polygon[(j + 1) % n])) {
          return false;
        }
      }
    }
  }
  return true;
}

absl::StatusOr<std::vector<Triangle>> TriangulateSimplePolygon(std::span<const Point2> polygon,
                                                               const ExecutionContext& execution) {
  const std::size_t n = polygon.size();
  if (!IsSimplePolygon(polygon)) {
    return absl::FailedPreconditionError("the polygon is not simple");
  }
  double area = 0;
  for (std::size_t i = 0; i < n; ++i) area += Orient2({0, 0}, polygon[i], polygon[(i + 1) % n]);
  if (!(area > 0)) return absl::FailedPreconditionError("the polygon is not counter-clockwise");
  std::vector<std::size_t> previous(n), next(n);
  for (std::size_t i = 0; i < n; ++i) previous[i] = (i + n - 1) % n, next[i] = (i + 1) % n;
  std::vector<std::uint8_t> clipped(n, 0);
  CellGrid grid(polygon, CellSize(polygon));
  for (std::size_t i = 0; i < n; ++i) grid.Insert(polygon[i], polygon[i], i);
  // An ear: a strictly convex corner whose triangle holds no other point of the polygon left,
  // not even on its sides (then its diagonal lies inside the polygon).
  auto is_ear = [&](std::size_t i) {
    const std::size_t a = previous[i], c = next[i];
    const Point2 &pa = polygon[a], &pb = polygon[i], &pc = polygon[c];
    if (!(Orient2(pa, pb, pc) > 0)) return false;
    bool blocked = false;
    grid.ForCells(Min(Min(pa, pb), pc), Max(Max(pa, pb), pc), [&](std::vector<std::size_t>& cell) {
      for (std::size_t p : cell) {
        if (blocked || clipped[p] || p == a || p == i || p == c) continue;
        blocked = InClosedTriangle(pa, pb, pc, polygon[p]);
      }
    });
    return !blocked;
  };
  std::vector<Triangle> triangles;
  triangles.reserve(n - 2);
  std::deque<std::size_t> candidates;
  for (std::size_t i = 0; i < n; ++i) candidates.push_back(i);
  std::size_t left = n;
  bool rescanned = false;
  while (left > 3) {
    if (candidates.empty()) {
      // A corner blocked by a point that has been clipped since is an ear now, though neither
      // of its neighbours changed: look at every corner left once more.
      if (rescanned) return absl::FailedPreconditionError("only degenerate ears are left");
      rescanned = true;
      for (std::size_t i = 0; i < n; ++i) {
        if (!clipped[i]) candidates.push_back(i);
      }
      continue;
    }
    const std::size_t i = candidates.front();
    candidates.pop_front();
    if (clipped[i] || !is_ear(i)) continue;
    if (triangles.size() % kEarsPerPoll == 0) RETURN_IF_ERROR(execution.CheckNotCancelled(kWhat));
    const std::size_t a = previous[i], c = next[i];
    triangles.push_back(
        {static_cast<VertexId>(a), static_cast<VertexId>(i), static_cast<VertexId>(c)});
    clipped[i] = 1;
    next[a] = c;
    previous[c] = a;
    --left;
    rescanned = false;
    candidates.push_back(a);
    candidates.push_back(c);
  }
  std::size_t last = 0;
  while (clipped[last]) ++last;
  const std::size_t a = previous[last], c = next[last];
  if (!(Orient2(polygon[a], polygon[last], polygon[c]) > 0)) {
    return absl::FailedPreconditionError("only degenerate ears are left");
  }
  triangles.push_back(
      {static_cast<VertexId>(a), static_cast<VertexId>(last), static_cast<VertexId>(c)});
  return triangles;
}

absl::StatusOr<PlanarTriangulation> RefinePolygonTriangulation(
    std::span<const Point2> polygon, std::vector<Triangle> triangles,
    std::span<const double> spacing, const PolygonRefinementOptions& options) {
  const std::size_t n = polygon.size();
  if (spacing.size() != n) {
    return absl::InvalidArgumentError(
        absl::StrFormat("%d spacings for a polygon of %d points", spacing.size(), n));
  }
  for (double s : spacing) {
    if (!(s > 0) || !std::isfinite(s)) {
      return absl::InvalidArgumentError(absl::StrFormat("a spacing must be positive, got %g", s));
    }
  }
  if (options.max_points < n) {
    return absl::ResourceExhaustedError(absl::StrFormat(
        "a polygon of %d points exceeds the budget of %d points", n, options.max_points));
  }
  for (double growth = 1; growth <= kMaxGrowth * (1 + 1e-12); growth *= kGrowthStep) {
    HalfedgeTriangulation mesh;
    mesh.points.assign(polygon.begin(), polygon.end());
    mesh.spacing.assign(spacing.begin(), spacing.end());
    mesh.triangles = triangles;
    mesh.BuildTwins();
    std::vector<std::int64_t> pending;
    for (std::size_t h = 0; h < mesh.twin.size(); ++h) pending.push_back(static_cast<int64_t>(h));
    mesh.Legalize(pending);
    pending.clear();
    bool over_budget = false, split = true;
    while (split && !over_budget) {
      RETURN_IF_ERROR(options.execution.CheckNotCancelled(kWhat));
      split = false;
      const std::size_t count = mesh.triangles.size();
      for (std::size_t t = 0; t < count; ++t) {
        const Triangle corners = mesh.triangles[t];
        const Point2 centroid = {
            (mesh.points[corners[0]].x + mesh.points[corners[1]].x + mesh.points[corners[2]].x) / 3,
            (mesh.points[corners[0]].y + mesh.points[corners[1]].y + mesh.points[corners[2]].y) /
                3};
        const double centroid_spacing =
            (mesh.spacing[corners[0]] + mesh.spacing[corners[1]] + mesh.spacing[corners[2]]) / 3;
        bool dense_enough = false;
        for (VertexId m : corners) {
          const double reach = kDensityFactor * Length(centroid, mesh.points[m]);
          if (!(reach > centroid_spacing) || !(reach > mesh.spacing[m])) dense_enough = true;
        }
        if (dense_enough) continue;
        if (mesh.points.size() >= options.max_points) {
          over_budget = true;
          break;
        }
        const auto p = static_cast<VertexId>(mesh.points.size());
        mesh.points.push_back(centroid);
        mesh.spacing.push_back(growth * centroid_spacing);
        mesh.Split(t, p, pending);
        split = true;
      }
    }
    if (over_budget) continue;
    if (options.keep_apart) {
      for (std::size_t h = 0; h < mesh.twin.size(); ++h) {
        const auto e = static_cast<std::int64_t>(h);
        if (mesh.twin[e] < e) continue;  // the polygon's edge, or seen from its other side
        const VertexId a = mesh.From(e), b = mesh.From(mesh.twin[e]);
        if (a >= n || b >= n || !options.keep_apart(a, b)) continue;
        const auto p = static_cast<VertexId>(mesh.points.size());
        mesh.points.push_back({0.5 * (mesh.points[a].x + mesh.points[b].x),
                               0.5 * (mesh.points[a].y + mesh.points[b].y)});
        mesh.spacing.push_back(0.5 * (mesh.spacing[a] + mesh.spacing[b]));
        mesh.SplitEdge(e, p);
      }
    }
    return PlanarTriangulation{std::move(mesh.points), std::move(mesh.triangles)};
  }
  return absl::ResourceExhaustedError(
      absl::StrFormat("the polygon's refinement needs more than %d points, even coarsening inward",
                      options.max_points));
}

}  // namespace geodesic
