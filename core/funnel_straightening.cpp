#include "core/funnel_straightening.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>
#include <utility>

#include "absl/strings/str_format.h"
#include "core/face_layout.h"
#include "core/status_macros.h"

namespace geodesic {
namespace {

using face_layout::CornerOf;
using face_layout::Cross2;
using face_layout::Dot2;
using face_layout::Length2;
using face_layout::Point2;

// A portal: the edge between two consecutive corridor faces, its ends as seen walking along the
// corridor (or the start or end point, a portal of one point).
struct Portal {
  Point2 left, right;
  VertexId left_vertex = kInvalidIndex, right_vertex = kInvalidIndex;
};

// A corner of the shortest path: the start, a strip vertex it bends at, or the end.
struct Bend {
  Point2 point;
  int portal = 0;  // index in the portal list (0: the start, size - 1: the end)
  VertexId vertex = kInvalidIndex;
};

double AngleBetween(Point2 a, Point2 b) { return std::atan2(std::abs(Cross2(a, b)), Dot2(a, b)); }

template <typename Surface>
class Strip {
 public:
  // Lays the corridor out in the plane: the first face as LayOutFace does, each next one
  // unfolded across the edge it shares with the one before.
  static absl::StatusOr<Strip> Unfold(const Surface& mesh, const std::vector<FaceId>& corridor,
                                      const SurfacePoint& start, const SurfacePoint& end) {
    Strip strip(mesh, corridor);
    if (corridor.empty()) return absl::InvalidArgumentError("the corridor has no face");
    strip.layout_.push_back(face_layout::LayOutFace(mesh, corridor[0]));
    for (std::size_t i = 1; i < corridor.size(); ++i) {
      const Triangle& before = mesh.triangle(corridor[i - 1]);
      const Triangle& t = mesh.triangle(corridor[i]);
      std::array<Point2, 3> p{};
      int third = -1;
      int shared[2], n = 0;
      for (int j = 0; j < 3; ++j) {
        const int corner = CornerOf(mesh, corridor[i - 1], t[j]);
        if (corner >= 0) {
          p[j] = strip.layout_[i - 1][corner];
          if (n < 2) shared[n] = j;
          ++n;
        } else {
          third = j;
        }
      }
      if (n != 2 || third < 0) {
        return absl::InvalidArgumentError(absl::StrFormat(
            "corridor faces %d and %d do not share an edge", corridor[i - 1], corridor[i]));
      }
      Point2 away{};
      for (int j = 0; j < 3; ++j) {
        if (CornerOf(mesh, corridor[i], before[j]) < 0) away = strip.layout_[i - 1][j];
      }
      const Vec3& c = mesh.position(t[third]);
      p[third] =
          unfolding::Unfold(p[shared[0]], p[shared[1]], Distance(mesh.position(t[shared[0]]), c),
                            Distance(mesh.position(t[shared[1]]), c), away);
      strip.layout_.push_back(p);
    }
    const auto start_b = face_layout::BarycentricInFace(mesh, start, corridor.front());
    const auto end_b = face_layout::BarycentricInFace(mesh, end, corridor.back());
    if (!start_b || !end_b) {
      return absl::InvalidArgumentError("the corridor does not hold its start and end");
    }
    strip.start_b_ = *start_b;
    strip.end_b_ = *end_b;
    return strip;
  }

  // The portals: the start, the shared edges in order, the end.
  std::vector<Portal> Portals() const {
    std::vector<Portal> portals;
    const Point2 s = face_layout::PointAt(layout_.front(), start_b_);
    portals.push_back({s, s});
    for (std::size_t i = 0; i + 1 < corridor_.size(); ++i) {
      const Triangle& t = mesh_.triangle(corridor_[i]);
      int ends[2], n = 0, behind = 0;
      for (int j = 0; j < 3; ++j) {
        if (CornerOf(mesh_, corridor_[i + 1], t[j]) >= 0) {
          ends[n++] = j;
        } else {
          behind = j;
        }
      }
      const Point2 a = layout_[i][ends[0]], b = layout_[i][ends[1]], w = layout_[i][behind];
      // Walking from the corner behind the edge across it, a counterclockwise (w, a, b) has a
      // on the right.
      if (Cross2(a - w, b - w) > 0) {
        portals.push_back({b, a, t[ends[1]], t[ends[0]]});
      } else {
        portals.push_back({a, b, t[ends[0]], t[ends[1]]});
      }
    }
    const Point2 e = face_layout::PointAt(layout_.back(), end_b_);
    portals.push_back({e, e});
    return portals;
  }

  const std::array<Point2, 3>& layout(std::size_t i) const { return layout_[i]; }
  const std::array<double, 3>& start_barycentric() const { return start_b_; }
  const std::array<double, 3>& end_barycentric() const { return end_b_; }

 private:
  Strip(const Surface& mesh, const std::vector<FaceId>& corridor)
      : mesh_(mesh), corridor_(corridor) {}
  const Surface& mesh_;
  const std::vector<FaceId>& corridor_;
  std::vector<std::array<Point2, 3>> layout_;
  std::array<double, 3> start_b_{}, end_b_{};
};

// The funnel algorithm: the corners of the shortest polyline through the portals in order.
std::vector<Bend> Funnel(const std::vector<Portal>& portals) {
  std::vector<Bend> bends;
  Point2 apex = portals[0].left, left = apex, right = apex;
  int apex_i = 0, left_i = 0, right_i = 0;
  bends.push_back({apex, 0, kInvalidIndex});
  auto same = [](Point2 a, Point2 b) { return a.x == b.x && a.y == b.y; };
  auto bend_at = [&](Point2 p, int i, VertexId v) {
    // The same corner again (the funnel restarts at a vertex several portals share): keep one.
    if (same(bends.back().point, p)) {
      bends.back().portal = i;
      return;
    }
    bends.push_back({p, i, v});
  };
  const int n = static_cast<int>(portals.size());
  for (int i = 1; i < n; ++i) {
    const Point2 l = portals[i].left, r = portals[i].right;
    // The right side narrows when r is left of (or on) the ray to the right point.
    if (Cross2(right - apex, r - apex) >= 0) {
      if (same(apex, right) || Cross2(left - apex, r - apex) < 0) {
        right = r;
        right_i = i;
      } else {
        // r is past the left side: the path bends at the left point.
        apex = left;
        apex_i = left_i;
        bend_at(apex, apex_i, portals[apex_i].left_vertex);
        left = right = apex;
        left_i = right_i = apex_i;
        i = apex_i;
        continue;
      }
    }
    if (Cross2(left - apex, l - apex) <= 0) {
      if (same(apex, left) || Cross2(right - apex, l - apex) > 0) {
        left = l;
        left_i = i;
      } else {
        apex = right;
        apex_i = right_i;
        bend_at(apex, apex_i, portals[apex_i].right_vertex);
        left = right = apex;
        left_i = right_i = apex_i;
        i = apex_i;
        continue;
      }
    }
  }
  if (!same(bends.back().point, portals.back().left) || bends.size() == 1) {
    bends.push_back({portals.back().left, n - 1, kInvalidIndex});
  } else {
    bends.back().portal = n - 1;
  }
  return bends;
}

template <typename Surface>
class Straightener {
 public:
  Straightener(const Surface& mesh, std::span<const double> field, const SurfacePoint& start,
               const SurfacePoint& end)
      : mesh_(mesh), field_(field), start_(start), end_(end) {}

  // The shortest path in `corridor`, and its corners.
  absl::StatusOr<StraightPath> Run(const std::vector<FaceId>& corridor,
                                   std::vector<Bend>* bends_out,
                                   std::vector<std::array<Point2, 3>>* layout_out) const {
    ASSIGN_OR_RETURN(const Strip<Surface> strip,
                     Strip<Surface>::Unfold(mesh_, corridor, start_, end_));
    const std::vector<Portal> portals = strip.Portals();
    const std::vector<Bend> bends = Funnel(portals);
    StraightPath path;
    path.corridor = corridor;
    path.points.push_back(FacePoint{corridor.front(), strip.start_barycentric()});
    Point2 last = bends.front().point;
    // Appends the point at `p` reached across face corridor[face_index].
    auto append = [&](Point2 p, std::size_t face_index, const std::array<double, 3>& b) {
      const double step = Length2(p - last);
      if (step <= 1e-12 * (Length2(p) + Length2(last))) return;
      path.length += step * face_layout::FaceScale(mesh_, corridor[face_index]);
      path.points.push_back(FacePoint{corridor[face_index], b});
      last = p;
    };
    for (std::size_t k = 1; k < bends.size(); ++k) {
      const Bend& a = bends[k - 1];
      const Bend& b = bends[k];
      const Point2 ab = b.point - a.point;
      for (int j = a.portal + 1; j < b.portal; ++j) {
        // Portal j is the edge between corridor faces j - 1 and j.
        const Portal& q = portals[j];
        const double denominator = Cross2(ab, q.right - q.left);
        double s = denominator != 0 ? -Cross2(ab, q.left - a.point) / denominator : 0.5;
        s = std::clamp(s, 0.0, 1.0);
        const Point2 x{q.left.x + s * (q.right.x - q.left.x),
                       q.left.y + s * (q.right.y - q.left.y)};
        std::array<double, 3> bary{};
        bary[CornerOf(mesh_, corridor[j - 1], q.left_vertex)] = 1 - s;
        bary[CornerOf(mesh_, corridor[j - 1], q.right_vertex)] = s;
        append(x, j - 1, bary);
      }
      if (k + 1 == bends.size()) {
        append(b.point, corridor.size() - 1, strip.end_barycentric());
      } else {
        append(b.point, b.portal - 1,
               face_layout::CornerBarycentric(CornerOf(mesh_, corridor[b.portal - 1], b.vertex)));
      }
    }
    if (bends_out) *bends_out = bends;
    if (layout_out) {
      layout_out->clear();
      for (std::size_t i = 0; i < corridor.size(); ++i) layout_out->push_back(strip.layout(i));
    }
    return path;
  }

  // The other side of the bend at `bends[k]`: the surface there, as an angle, and the run of
  // corridor faces around the bend's vertex, [lo, hi]. Computed for every bend of a path to
  // choose which one to re-route, so it builds nothing.
  struct OtherSide {
    double angle;
    int lo, hi;
  };
  // nullopt when that side has pi of surface or more, or the bend's vertex is on a boundary.
  std::optional<OtherSide> OtherSideOf(const std::vector<FaceId>& corridor,
                                       const std::vector<Bend>& bends,
                                       const std::vector<std::array<Point2, 3>>& layout,
                                       std::size_t k) const {
    const VertexId v = bends[k].vertex;
    const int last = static_cast<int>(corridor.size()) - 1;
    // The run of corridor faces around v that the bend's portal (between faces j - 1, j) is in.
    int lo = bends[k].portal - 1, hi = bends[k].portal;
    while (lo > 0 && CornerOf(mesh_, corridor[lo - 1], v) >= 0) --lo;
    while (hi < last && CornerOf(mesh_, corridor[hi + 1], v) >= 0) ++hi;
    double around = 0;
    for (HalfedgeId corner : mesh_.vertex_corners(v)) {
      const FaceId f = TriangleMesh::face_of(corner);
      const int c = static_cast<int>(corner % 3);
      // A boundary vertex: there is no other side to go round.
      if (mesh_.opposite(corner) == kInvalidIndex ||
          mesh_.opposite(TriangleMesh::halfedge(f, (c + 2) % 3)) == kInvalidIndex) {
        return std::nullopt;
      }
      around += face_layout::CornerAngle(mesh_, f, c);
    }
    // The angle the path turns through on the corridor's side: from the incoming segment to
    // the first edge at v inside the run, the run's inner corners, the last edge to the
    // outgoing segment.
    auto other_end = [&](int i) {  // the other vertex of the edge between faces i and i + 1
      const Triangle& t = mesh_.triangle(corridor[i]);
      for (int j = 0; j < 3; ++j) {
        if (t[j] != v && CornerOf(mesh_, corridor[i + 1], t[j]) >= 0) return j;
      }
      return -1;
    };
    const int v_lo = CornerOf(mesh_, corridor[lo], v);
    const Point2 at = layout[lo][v_lo];
    double side = AngleBetween(bends[k - 1].point - at, layout[lo][other_end(lo)] - at);
    for (int i = lo + 1; i < hi; ++i) {
      side += face_layout::CornerAngle(mesh_, corridor[i], CornerOf(mesh_, corridor[i], v));
    }
    const int y = other_end(hi - 1);
    const VertexId y_vertex = mesh_.triangle(corridor[hi - 1])[y];
    const Point2 y_point = layout[hi][CornerOf(mesh_, corridor[hi], y_vertex)];
    const Point2 at_hi = layout[hi][CornerOf(mesh_, corridor[hi], v)];
    side += AngleBetween(y_point - at_hi, bends[k + 1].point - at_hi);
    const double other = around - side;
    if (!(other < std::numbers::pi - 1e-9)) return std::nullopt;
    return OtherSide{other, lo, hi};
  }

  // The corridor re-routed round the other side of the bend at `bends[k]` (`side`, from
  // OtherSideOf); nullopt when that side cannot be walked (faces the field does not cover).
  std::optional<std::vector<FaceId>> Reroute(const std::vector<FaceId>& corridor,
                                             const std::vector<Bend>& bends, std::size_t k,
                                             const OtherSide& side) const {
    const VertexId v = bends[k].vertex;
    const int lo = side.lo, hi = side.hi;
    auto other_end = [&](int i) {  // as in OtherSideOf
      const Triangle& t = mesh_.triangle(corridor[i]);
      for (int j = 0; j < 3; ++j) {
        if (t[j] != v && CornerOf(mesh_, corridor[i + 1], t[j]) >= 0) return j;
      }
      return -1;
    };
    // Round v the other way: from corridor[lo] across its other edge at v.
    const Triangle& t = mesh_.triangle(corridor[lo]);
    const VertexId inside = t[other_end(lo)];
    VertexId first_step = kInvalidIndex;
    for (VertexId u : t) {
      if (u != v && u != inside) first_step = u;
    }
    auto usable = [&](FaceId f) { return face_layout::FieldCovers(mesh_, field_, f); };
    auto fan = face_layout::FanBetween(mesh_, v, corridor[lo], corridor[hi], first_step, usable);
    if (!fan) return std::nullopt;
    std::vector<FaceId> rerouted(corridor.begin(), corridor.begin() + lo + 1);
    rerouted.insert(rerouted.end(), fan->begin(), fan->end());
    rerouted.insert(rerouted.end(), corridor.begin() + hi, corridor.end());
    face_layout::RemoveLoops(rerouted);
    return rerouted;
  }

 private:
  const Surface& mesh_;
  std::span<const double> field_;
  const SurfacePoint& start_;
  const SurfacePoint& end_;
};

template <typename Surface>
absl::StatusOr<StraightPath> Straighten(const Surface& mesh, std::span<const double> field,
                                        std::vector<FaceId> corridor, const SurfacePoint& start,
                                        const SurfacePoint& end,
                                        const StraighteningOptions& options) {
  const Straightener<Surface> straightener(mesh, field, start, end);
  std::vector<Bend> bends;
  std::vector<std::array<Point2, 3>> layout;
  ASSIGN_OR_RETURN(StraightPath best, straightener.Run(corridor, &bends, &layout));
  std::vector<VertexId> refused;  // bends whose re-routing did not shorten the path
  while (best.reroutes < options.max_reroutes) {
    // The bend with the least surface on its other side goes first (the first of equals in
    // path order), among those whose other side can be walked: the sides are ranked first and
    // only the chosen one's corridor is built, since building one costs the corridor's length.
    std::vector<std::pair<double, std::size_t>> ranked;  // (other side's angle, bend)
    std::vector<typename Straightener<Surface>::OtherSide> sides(bends.size());
    for (std::size_t k = 1; k + 1 < bends.size(); ++k) {
      if (bends[k].vertex == kInvalidIndex ||
          std::find(refused.begin(), refused.end(), bends[k].vertex) != refused.end()) {
        continue;
      }
      if (auto side = straightener.OtherSideOf(best.corridor, bends, layout, k)) {
        sides[k] = *side;
        ranked.push_back({side->angle, k});
      }
    }
    std::sort(ranked.begin(), ranked.end());
    std::optional<std::vector<FaceId>> chosen;
    VertexId chosen_vertex = kInvalidIndex;
    for (const auto& [angle, k] : ranked) {
      chosen = straightener.Reroute(best.corridor, bends, k, sides[k]);
      if (chosen) {
        chosen_vertex = bends[k].vertex;
        break;
      }
    }
    if (!chosen) break;
    std::vector<Bend> new_bends;
    std::vector<std::array<Point2, 3>> new_layout;
    absl::StatusOr<StraightPath> shorter = straightener.Run(*chosen, &new_bends, &new_layout);
    if (!shorter.ok() || !(shorter->length < best.length)) {
      refused.push_back(chosen_vertex);
      continue;
    }
    shorter->reroutes = best.reroutes + 1;
    best = *std::move(shorter);
    bends = std::move(new_bends);
    layout = std::move(new_layout);
  }
  return best;
}

}  // namespace

absl::StatusOr<StraightPath> StraightenInCorridor(
    const TriangleMesh& mesh, std::span<const double> field, std::vector<FaceId> corridor,
    const SurfacePoint& start, const SurfacePoint& end, const StraighteningOptions& options) {
  return Straighten(mesh, field, std::move(corridor), start, end, options);
}

absl::StatusOr<StraightPath> StraightenInCorridor(
    const ExtendedMesh& mesh, std::span<const double> field, std::vector<FaceId> corridor,
    const SurfacePoint& start, const SurfacePoint& end, const StraighteningOptions& options) {
  return Straighten(mesh, field, std::move(corridor), start, end, options);
}

}  // namespace geodesic
