#include "core/gradient_trace.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <unordered_map>
#include <utility>
#include <variant>

#include "absl/strings/str_format.h"
#include "core/face_layout.h"
#include "core/status_macros.h"

namespace geodesic {
namespace {

using face_layout::BarycentricRates;
using face_layout::CornerBarycentric;
using face_layout::CornerOf;
using face_layout::LayOutFace;
using face_layout::LinearGradient;
using face_layout::Point2;

// A barycentric coordinate this small is on the edge opposite its corner: round-off of the
// steps that put the point there, relative to coordinates of order 1.
constexpr double kOnEdge = 1e-12;

// The faces that hold a source on their closure, and the source's coordinates there.
template <typename Surface>
class SourceFaces {
 public:
  SourceFaces(const Surface& mesh, std::span<const SurfacePoint> sources)
      : mesh_(mesh), sources_(sources) {
    for (std::size_t i = 0; i < sources.size(); ++i) {
      const SurfacePoint& s = sources[i];
      VertexId pivot;
      if (const VertexId* v = std::get_if<VertexId>(&s.location)) {
        pivot = *v;
        source_vertex_.emplace(*v, i);
      } else {
        const FacePoint& p = std::get<FacePoint>(s.location);
        int k = 0;
        while (p.barycentric[k] == 0) ++k;
        pivot = mesh.triangle(p.face)[k];
      }
      // Every face around a corner the source has weight on that holds all such corners.
      for (HalfedgeId corner : mesh.vertex_corners(pivot)) {
        const FaceId f = TriangleMesh::face_of(corner);
        if (face_layout::BarycentricInFace(mesh, s, f)) faces_.emplace(f, i);
      }
    }
  }

  // The source on face f nearest `from` (coordinates in f), if f holds one.
  std::optional<std::pair<std::size_t, std::array<double, 3>>> Nearest(
      FaceId f, const std::array<double, 3>& from) const {
    auto [begin, end] = faces_.equal_range(f);
    if (begin == end) return std::nullopt;
    const std::array<Point2, 3> layout = LayOutFace(mesh_, f);
    const Point2 p = face_layout::PointAt(layout, from);
    std::optional<std::pair<std::size_t, std::array<double, 3>>> best;
    double best_distance = kInfinityValue;
    for (auto it = begin; it != end; ++it) {
      const std::array<double, 3> b =
          *face_layout::BarycentricInFace(mesh_, sources_[it->second], f);
      const double d = face_layout::Length2(face_layout::PointAt(layout, b) - p);
      if (d < best_distance) {
        best_distance = d;
        best = std::pair{it->second, b};
      }
    }
    return best;
  }
  bool HasFace(FaceId f) const { return faces_.count(f) > 0; }
  std::optional<std::size_t> SourceAtVertex(VertexId v) const {
    auto it = source_vertex_.find(v);
    if (it == source_vertex_.end()) return std::nullopt;
    return it->second;
  }

 private:
  static constexpr double kInfinityValue = std::numeric_limits<double>::infinity();
  const Surface& mesh_;
  std::span<const SurfacePoint> sources_;
  std::unordered_multimap<FaceId, std::size_t> faces_;
  std::unordered_map<VertexId, std::size_t> source_vertex_;
};

// Joins consecutive corridor faces that share only a vertex (the descent passed through it)
// with the shorter of the two fans between them around it.
template <typename Surface>
absl::StatusOr<std::vector<FaceId>> CloseCorridor(const Surface& mesh,
                                                  std::span<const double> field,
                                                  const std::vector<FaceId>& faces) {
  std::vector<FaceId> closed;
  auto usable = [&](FaceId f) { return face_layout::FieldCovers(mesh, field, f); };
  for (FaceId f : faces) {
    if (closed.empty()) {
      closed.push_back(f);
      continue;
    }
    const FaceId last = closed.back();
    if (f == last) continue;
    const int shared = face_layout::SharedVertexCount(mesh, last, f);
    if (shared == 1) {
      VertexId v = kInvalidIndex;
      for (VertexId u : mesh.triangle(last)) {
        if (CornerOf(mesh, f, u) >= 0) v = u;
      }
      const Triangle& t = mesh.triangle(last);
      const int k = CornerOf(mesh, last, v);
      std::optional<std::vector<FaceId>> best;
      for (VertexId first : {t[(k + 1) % 3], t[(k + 2) % 3]}) {
        auto fan = face_layout::FanBetween(mesh, v, last, f, first, usable);
        if (fan && (!best || fan->size() < best->size())) best = std::move(fan);
      }
      if (!best) {
        return absl::InternalError(absl::StrFormat(
            "the descent passed vertex %d between faces %d and %d, which no fan joins", v, last,
            f));
      }
      closed.insert(closed.end(), best->begin(), best->end());
    } else if (shared == 0) {
      return absl::InternalError(
          absl::StrFormat("the descent jumped from face %d to face %d", last, f));
    }
    closed.push_back(f);
  }
  face_layout::RemoveLoops(closed);
  return closed;
}

template <typename Surface>
absl::StatusOr<GradientTrace> Trace(const Surface& mesh, std::span<const double> field,
                                    const SurfacePoint& start,
                                    std::span<const SurfacePoint> sources,
                                    const GradientTraceOptions& options) {
  const SourceFaces<Surface> source_faces(mesh, sources);
  const std::size_t max_steps = options.max_steps ? options.max_steps : 4 * mesh.num_faces() + 64;
  auto usable = [&](FaceId f) { return face_layout::FieldCovers(mesh, field, f); };

  GradientTrace trace;
  std::vector<FaceId> faces;
  std::vector<VertexId> visited;  // vertices the walk stood on

  // The walk stands on a face (point `b` of `face`, entered across the edge opposite corner
  // `entered`, or -1) or on a vertex (`vertex`, reached on `face`).
  bool on_vertex = false;
  FaceId face = 0;
  std::array<double, 3> b{};
  int entered = -1;
  VertexId vertex = 0;
  if (const VertexId* v = std::get_if<VertexId>(&start.location)) {
    on_vertex = true;
    vertex = *v;
    if (mesh.vertex_corners(*v).empty()) {
      return absl::InternalError(absl::StrFormat("vertex %d has no face", *v));
    }
    face = TriangleMesh::face_of(mesh.vertex_corners(*v)[0]);
  } else {
    const FacePoint& p = std::get<FacePoint>(start.location);
    face = p.face;
    b = p.barycentric;
    faces.push_back(face);
    trace.points.push_back(p);
  }

  auto lower_end = [&](FaceId f, int opposite_corner) {
    const Triangle& t = mesh.triangle(f);
    const VertexId u = t[(opposite_corner + 1) % 3], w = t[(opposite_corner + 2) % 3];
    return field[u] <= field[w] ? u : w;
  };
  // Moves onto the neighbour across the edge of `face` opposite corner k, if the field covers it.
  auto cross = [&](int k) {
    const HalfedgeId o = mesh.opposite(TriangleMesh::halfedge(face, (k + 1) % 3));
    if (o == kInvalidIndex || !usable(TriangleMesh::face_of(o))) return false;
    const FaceId next = TriangleMesh::face_of(o);
    const Triangle& n = mesh.triangle(next);
    std::array<double, 3> nb{};
    for (int j = 0; j < 3; ++j) {
      const int corner = CornerOf(mesh, face, n[j]);
      if (corner >= 0) {
        nb[j] = b[corner];
      } else {
        entered = j;
        nb[j] = 0;
      }
    }
    face = next;
    b = nb;
    faces.push_back(face);
    return true;
  };
  auto stand_on = [&](VertexId v) {
    on_vertex = true;
    vertex = v;
  };

  for (std::size_t step = 0;; ++step) {
    if (step > max_steps) {
      return absl::InternalError(
          absl::StrFormat("the descent met no source within %d steps", max_steps));
    }
    if (!on_vertex) {
      if (auto source = source_faces.Nearest(face, b)) {
        trace.points.push_back(FacePoint{face, source->second});
        trace.source = source->first;
        break;
      }
      const Triangle& t = mesh.triangle(face);
      const std::array<double, 3> d = {field[t[0]], field[t[1]], field[t[2]]};
      const int lowest = static_cast<int>(std::min_element(d.begin(), d.end()) - d.begin());
      const std::array<Point2, 3> layout = LayOutFace(mesh, face);
      const Point2 g = LinearGradient(layout, d);
      const Point2 down{-g.x, -g.y};
      if (!usable(face) || !(face_layout::Length2(g) > 0)) {
        // A flat face (or a start beside unreached corners): its lowest corner is the way on.
        trace.points.push_back(FacePoint{face, CornerBarycentric(lowest)});
        stand_on(t[lowest]);
        continue;
      }
      const std::array<double, 3> rates = BarycentricRates(layout, down);
      // On an edge the descent leaves the face by at once: into the neighbour, or, where both
      // faces push towards the edge (a valley), along it to its lower end.
      int leaving = -1;
      for (int k = 0; k < 3; ++k) {
        if (b[k] <= kOnEdge && rates[k] < 0 && (leaving < 0 || rates[k] < rates[leaving])) {
          leaving = k;
        }
      }
      if (leaving >= 0) {
        if (leaving == entered || !cross(leaving)) {
          const VertexId end = lower_end(face, leaving);
          trace.points.push_back(FacePoint{face, CornerBarycentric(CornerOf(mesh, face, end))});
          stand_on(end);
        }
        continue;
      }
      int exit = -1;
      double t_exit = 0;
      for (int k = 0; k < 3; ++k) {
        if (rates[k] >= 0) continue;
        const double t_k = b[k] / -rates[k];
        if (exit < 0 || t_k < t_exit) {
          exit = k;
          t_exit = t_k;
        }
      }
      double total = 0;
      for (int k = 0; k < 3; ++k) {
        b[k] = std::max(0.0, b[k] + t_exit * rates[k]);
        if (k == exit) b[k] = 0;
        total += b[k];
      }
      for (double& x : b) x /= total;
      const int top = static_cast<int>(std::max_element(b.begin(), b.end()) - b.begin());
      if (b[top] >= 1 - 1e-9) {
        trace.points.push_back(FacePoint{face, CornerBarycentric(top)});
        stand_on(t[top]);
        continue;
      }
      trace.points.push_back(FacePoint{face, b});
      if (!cross(exit)) {
        const VertexId end = lower_end(face, exit);
        trace.points.push_back(FacePoint{face, CornerBarycentric(CornerOf(mesh, face, end))});
        stand_on(end);
      }
      continue;
    }

    // On a vertex.
    const VertexId v = vertex;
    if (trace.points.empty()) {
      trace.points.push_back(FacePoint{face, CornerBarycentric(CornerOf(mesh, face, v))});
    }
    if (auto source = source_faces.SourceAtVertex(v)) {
      if (faces.empty() || CornerOf(mesh, faces.back(), v) < 0) faces.push_back(face);
      trace.source = *source;
      break;
    }
    visited.push_back(v);
    // A face around v that holds a source: step in, the source is straight ahead.
    std::optional<FaceId> into;
    for (HalfedgeId corner : mesh.vertex_corners(v)) {
      const FaceId f = TriangleMesh::face_of(corner);
      if (usable(f) && source_faces.HasFace(f)) into = f;
    }
    // Else the steepest face whose corner at v the descent leaves into.
    double steepest = 0;
    if (!into) {
      for (HalfedgeId corner : mesh.vertex_corners(v)) {
        const FaceId f = TriangleMesh::face_of(corner);
        if (!usable(f)) continue;
        const Triangle& t = mesh.triangle(f);
        const std::array<Point2, 3> layout = LayOutFace(mesh, f);
        const Point2 g = LinearGradient(layout, {field[t[0]], field[t[1]], field[t[2]]});
        const double slope = face_layout::Length2(g);
        if (!(slope > steepest)) continue;
        const std::array<double, 3> rates = BarycentricRates(layout, Point2{-g.x, -g.y});
        const int k = static_cast<int>(corner % 3);
        const double tolerance = 1e-12 * slope;
        if (rates[(k + 1) % 3] >= -tolerance && rates[(k + 2) % 3] >= -tolerance && rates[k] < 0) {
          steepest = slope;
          into = f;
        }
      }
    }
    if (into) {
      face = *into;
      b = CornerBarycentric(CornerOf(mesh, face, v));
      entered = -1;
      on_vertex = false;
      faces.push_back(face);
      continue;
    }
    // Else the steepest edge down; on a local minimum of the field away from the sources, the
    // lowest neighbour not stood on yet.
    VertexId next = kInvalidIndex;
    FaceId along = 0;
    double best = 0;
    bool downhill = false;
    for (HalfedgeId corner : mesh.vertex_corners(v)) {
      const FaceId f = TriangleMesh::face_of(corner);
      if (!usable(f)) continue;
      const Triangle& t = mesh.triangle(f);
      for (int j = 1; j <= 2; ++j) {
        const VertexId u = t[(corner % 3 + j) % 3];
        const double drop = (field[v] - field[u]) / Distance(mesh.position(v), mesh.position(u));
        if (drop > 0 && (!downhill || drop > best)) {
          downhill = true;
          best = drop;
          next = u;
          along = f;
        } else if (!downhill && std::find(visited.begin(), visited.end(), u) == visited.end() &&
                   (next == kInvalidIndex || field[u] < field[next])) {
          next = u;
          along = f;
        }
      }
    }
    if (next == kInvalidIndex) {
      return absl::InternalError(absl::StrFormat("the descent found no way on from vertex %d", v));
    }
    faces.push_back(along);
    face = along;
    trace.points.push_back(FacePoint{face, CornerBarycentric(CornerOf(mesh, face, next))});
    stand_on(next);
  }

  ASSIGN_OR_RETURN(trace.corridor, CloseCorridor(mesh, field, faces));
  return trace;
}

}  // namespace

absl::StatusOr<GradientTrace> TraceFieldGradient(const TriangleMesh& mesh,
                                                 std::span<const double> field,
                                                 const SurfacePoint& start,
                                                 std::span<const SurfacePoint> sources,
                                                 const GradientTraceOptions& options) {
  return Trace(mesh, field, start, sources, options);
}

absl::StatusOr<GradientTrace> TraceFieldGradient(const ExtendedMesh& mesh,
                                                 std::span<const double> field,
                                                 const SurfacePoint& start,
                                                 std::span<const SurfacePoint> sources,
                                                 const GradientTraceOptions& options) {
  return Trace(mesh, field, start, sources, options);
}

}  // namespace geodesic
