// The per-query state of a fast-marching sweep: tentative distances, the priority queue and the
// neighbourhood relaxation shared by the plain and the open-boundary solvers. Internal to core.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "core/marching_stencils.h"
#include "core/surface_point.h"
#include "core/triangle_mesh.h"

namespace geodesic {

// A proposed value for a vertex, with where it came from.
struct Candidate {
  double value;  // the plain FMM value (causal wavefront, else the best point-source restart)
  // The wavefront model's value even when not causal (+inf when the model does not apply).
  double wavefront_value;
  // The vertex the wave restarted from when `value` is a point-source value, else kInvalidIndex.
  VertexId pivot;
  VertexId parents[2];  // the known vertices the value was computed from
  int num_parents;
};

// `Surface` is a TriangleMesh, or a mesh extended by extra faces (extended_mesh.h): anything
// with the TriangleMesh's num_vertices(), position(), triangle(), edge_length() and
// vertex_corners(); `Stencils` is its MarchingStencils (or the extended mesh's), with
// virtual_stencils_of() and virtual_stencil().
template <typename Surface = TriangleMesh, typename Stencils = MarchingStencils>
class MarchingFront {
 public:
  enum State : std::uint8_t { kFar = 0, kTrial = 1, kAccepted = 2 };

  MarchingFront(const Surface& mesh, const Stencils& stencils, UpdateRule rule,
                bool unfold_obtuse_corners = true)
      : mesh_(mesh),
        stencils_(stencils),
        rule_(rule),
        unfold_(unfold_obtuse_corners),
        distance_(mesh.num_vertices(), std::numeric_limits<double>::infinity()),
        key_(mesh.num_vertices(), std::numeric_limits<double>::infinity()),
        state_(mesh.num_vertices(), kFar),
        frozen_(mesh.num_vertices(), 0) {
    heap_.reserve(mesh.num_vertices() / 4 + 16);
  }

  // Fixes the exact distances the sources give: 0 at a vertex source, the straight distance
  // within the face to the face's corners for a point source. Sources are validated already.
  void SeedSources(std::span<const SurfacePoint> sources) {
    for (const SurfacePoint& s : sources) {
      if (const VertexId* v = std::get_if<VertexId>(&s.location)) {
        Freeze(*v, 0.0);
        continue;
      }
      const FacePoint& fp = std::get<FacePoint>(s.location);
      const Vec3 x = PositionOf(mesh_, s);
      for (VertexId v : mesh_.triangle(fp.face)) Freeze(v, Distance(x, mesh_.position(v)));
    }
  }

  double distance(VertexId v) const { return distance_[v]; }
  bool is_accepted(VertexId v) const { return state_[v] == kAccepted; }
  bool is_frozen(VertexId v) const { return frozen_[v] != 0; }

  // Lowers v's tentative value (and queue key) when `value` improves it. Returns whether it did.
  bool Offer(VertexId v, double value) { return Offer(v, value, value); }
  bool Offer(VertexId v, double value, double key) {
    if (state_[v] == kAccepted || frozen_[v] || !(value < distance_[v])) return false;
    distance_[v] = value;
    Push(v, key);
    return true;
  }
  // Sets a value on an accepted vertex and puts it back in the queue (label correction).
  void Reopen(VertexId v, double value, double key) {
    distance_[v] = value;
    state_[v] = kTrial;
    Push(v, key);
  }
  // Places a known value without queueing it (the caller accepts it directly).
  void SetAccepted(VertexId v, double value) {
    distance_[v] = value;
    state_[v] = kAccepted;
  }

  // The trial vertex of smallest key, or kInvalidIndex when the queue is empty. Stale queue
  // entries (superseded keys) are skipped.
  VertexId PopNext() {
    while (!heap_.empty()) {
      std::pop_heap(heap_.begin(), heap_.end(), Later);
      const Entry e = heap_.back();
      heap_.pop_back();
      if (state_[e.vertex] == kTrial && e.key == key_[e.vertex]) return e.vertex;
    }
    return kInvalidIndex;
  }
  double key(VertexId v) const { return key_[v]; }
  // Limits RelaxNeighbours to targets whose entry in `mask` is non-zero; `mask` must outlive
  // the front.
  void RestrictTargets(const std::vector<std::uint8_t>& mask) { target_mask_ = &mask; }
  void Accept(VertexId v) { state_[v] = kAccepted; }

  // Calls visit(target, candidate) for every update that accepting v enables: the two-point
  // updates of triangles (and virtual stencils) whose other known vertex is accepted, and the
  // one-point update along each edge of v otherwise. Frozen targets are skipped, and so are
  // accepted ones unless kVisitAccepted (for label-correcting sweeps).
  template <bool kVisitAccepted = false, typename Visit>
  void RelaxNeighbours(VertexId v, Visit&& visit) const {
    const double dv = distance_[v];
    for (HalfedgeId corner : mesh_.vertex_corners(v)) {
      const FaceId f = TriangleMesh::face_of(corner);
      const int k = static_cast<int>(corner % 3);
      const Triangle& t = mesh_.triangle(f);
      for (int step = 1; step <= 2; ++step) {
        const int kt = (k + step) % 3;  // target corner
        const VertexId target = t[kt];
        if (!IsTarget<kVisitAccepted>(target, dv)) continue;
        const VertexId other = t[(k + 3 - step) % 3];
        const HalfedgeId target_corner = 3 * f + kt;
        // The direct update runs even at a split obtuse corner: where it is causal it is as good
        // as the virtual stencils, and taking the better of both measured lower E_exact.
        if (state_[other] == kAccepted) {
          const VertexId p = t[(kt + 1) % 3], q = t[(kt + 2) % 3];
          visit(target, TwoPoint(CornerGeometry(mesh_, f, kt), p, q));
        } else {
          // Edge target -> v: half-edge from corner kt to kt + 1 when v follows target.
          const double length = (t[(kt + 1) % 3] == v) ? mesh_.edge_length(target_corner)
                                                       : mesh_.edge_length(3 * f + (kt + 2) % 3);
          visit(target,
                Candidate{dv + length, std::numeric_limits<double>::infinity(), v, {v, v}, 1});
        }
      }
    }
    if (!unfold_) return;
    for (std::uint32_t i : stencils_.virtual_stencils_of(v)) {
      const VirtualStencil& s = stencils_.virtual_stencil(i);
      if (!IsTarget<kVisitAccepted>(s.target, dv)) continue;
      const VertexId other = s.p == v ? s.q : s.p;
      if (state_[other] != kAccepted) continue;
      visit(s.target, TwoPoint(s.geometry, s.p, s.q));
    }
  }

  // The final field: accepted values, +inf elsewhere.
  std::vector<double> TakeAcceptedDistances() {
    for (std::size_t v = 0; v < distance_.size(); ++v) {
      if (state_[v] != kAccepted) distance_[v] = std::numeric_limits<double>::infinity();
    }
    return std::move(distance_);
  }

 private:
  struct Entry {
    double key;
    VertexId vertex;
  };
  static bool Later(const Entry& a, const Entry& b) { return a.key > b.key; }

  // Whether relaxing from a vertex at distance `from` may lower v. An accepted vertex already
  // at or below `from` cannot be lowered by a wave passing through the nearer vertex.
  template <bool kVisitAccepted>
  bool IsTarget(VertexId v, double from) const {
    if (frozen_[v] || (target_mask_ != nullptr && (*target_mask_)[v] == 0)) return false;
    if (state_[v] != kAccepted) return true;
    return kVisitAccepted && distance_[v] > from;
  }

  void Push(VertexId v, double key) {
    key_[v] = key;
    state_[v] = kTrial;
    heap_.push_back({key, v});
    std::push_heap(heap_.begin(), heap_.end(), Later);
  }
  void Freeze(VertexId v, double value) {
    if (frozen_[v] && distance_[v] <= value) return;
    frozen_[v] = 1;
    distance_[v] = value;
    Push(v, value);
  }

  Candidate TwoPoint(const StencilGeometry& g, VertexId p, VertexId q) const {
    const TriangleUpdate u = UpdateFromEdge(g, distance_[p], distance_[q], rule_);
    Candidate c{u.value, u.wavefront_value, kInvalidIndex, {p, q}, 2};
    if (u.kind == UpdateKind::kPivotP) {
      c.pivot = p;
      c.num_parents = 1;
    } else if (u.kind == UpdateKind::kPivotQ) {
      c.pivot = q;
      c.parents[0] = q;
      c.num_parents = 1;
    }
    return c;
  }

  const Surface& mesh_;
  const Stencils& stencils_;
  UpdateRule rule_;
  bool unfold_;
  std::vector<double> distance_;
  std::vector<double> key_;
  std::vector<std::uint8_t> state_;
  std::vector<std::uint8_t> frozen_;
  std::vector<Entry> heap_;
  const std::vector<std::uint8_t>* target_mask_ = nullptr;
};

}  // namespace geodesic
