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
  MarchingFront(const Surface& mesh, const Stencils& stencils, UpdateRule rule,
                bool unfold_obtuse_corners = true)
      : mesh_(mesh),
        stencils_(stencils),
        rule_(rule),
        unfold_(unfold_obtuse_corners),
        vertices_(mesh.num_vertices()) {
    heap_.reserve(1024);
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

  double distance(VertexId v) const { return vertices_[v].distance; }
  bool is_accepted(VertexId v) const { return (vertices_[v].flags & kStateMask) == kAccepted; }
  bool is_frozen(VertexId v) const { return (vertices_[v].flags & kFrozen) != 0; }

  // Lowers v's tentative value (and queue key) when `value` improves it. Returns whether it did.
  bool Offer(VertexId v, double value) { return Offer(v, value, value); }
  bool Offer(VertexId v, double value, double key) {
    VertexState& state = vertices_[v];
    if ((state.flags & (kAccepted | kFrozen)) != 0 || !(value < state.distance)) return false;
    state.distance = value;
    Push(v, key);
    return true;
  }
  // Sets a value on an accepted vertex and puts it back in the queue (label correction).
  void Reopen(VertexId v, double value, double key) {
    vertices_[v].distance = value;
    Push(v, key);
  }
  // Places a known value without queueing it (the caller accepts it directly).
  void SetAccepted(VertexId v, double value) {
    vertices_[v].distance = value;
    SetState(v, kAccepted);
  }

  // The trial vertex of smallest key, or kInvalidIndex when the queue is empty. Entries of
  // vertices accepted while queued (SetAccepted) are dropped.
  VertexId PopNext() {
    while (!heap_.empty()) {
      const VertexId v = heap_.front().vertex;
      RemoveTop();
      if ((vertices_[v].flags & kStateMask) == kTrial) return v;
    }
    return kInvalidIndex;
  }
  // Limits RelaxNeighbours to targets whose entry in `mask` (one per vertex) is non-zero. Kept
  // as a bit of each vertex's state, which every target test reads anyway: a mask of its own
  // cost the march one more scattered read per test.
  void RestrictTargets(std::span<const std::uint8_t> mask) {
    for (std::size_t v = 0; v < vertices_.size(); ++v) {
      if (mask[v] == 0) vertices_[v].flags |= kNotTarget;
    }
  }
  void Accept(VertexId v) { SetState(v, kAccepted); }

  // Calls visit(target, candidate) for every update that accepting v enables: the two-point
  // updates of triangles (and virtual stencils) whose other known vertex is accepted, and the
  // one-point update along each edge of v otherwise. Frozen targets are skipped, and so are
  // accepted ones unless kVisitAccepted (for label-correcting sweeps).
  template <bool kVisitAccepted = false, typename Visit>
  void RelaxNeighbours(VertexId v, Visit&& visit) const {
    const double dv = vertices_[v].distance;
    for (HalfedgeId corner : mesh_.vertex_corners(v)) {
      const FaceId f = TriangleMesh::face_of(corner);
      const int k = static_cast<int>(corner % 3);
      const Triangle& t = mesh_.triangle(f);
      for (int step = 1; step <= 2; ++step) {
        const int kt = (k + step) % 3;  // target corner
        const VertexId target = t[kt];
        if (!IsTarget<kVisitAccepted>(target, dv)) continue;
        const VertexId other = t[(k + 3 - step) % 3];
        // The direct update runs even at a split obtuse corner: where it is causal it is as good
        // as the virtual stencils, and taking the better of both measured lower E_exact.
        if (is_accepted(other)) {
          const VertexId p = t[(kt + 1) % 3], q = t[(kt + 2) % 3];
          visit(target, TwoPoint(CornerGeometry(mesh_, f, kt), p, q));
        } else {
          // Edge target -> v: half-edge from corner kt to kt + 1 when v follows target.
          const double length =
              mesh_.edge_length(3 * f + ((t[(kt + 1) % 3] == v) ? kt : (kt + 2) % 3));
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
      if (!is_accepted(other)) continue;
      visit(s.target, TwoPoint(s.geometry, s.p, s.q));
    }
  }

  // The final field: accepted values, +inf elsewhere.
  std::vector<double> AcceptedDistances() const {
    std::vector<double> distance(vertices_.size());
    for (std::size_t v = 0; v < vertices_.size(); ++v) {
      distance[v] = (vertices_[v].flags & kStateMask) == kAccepted
                        ? vertices_[v].distance
                        : std::numeric_limits<double>::infinity();
    }
    return distance;
  }

 private:
  // VertexState::flags: the state in the low two bits, kFrozen and kNotTarget above.
  enum Flag : std::uint8_t {
    kFar = 0,
    kTrial = 1,
    kAccepted = 2,
    kStateMask = 3,
    kFrozen = 4,
    kNotTarget = 8,  // outside RestrictTargets' mask
  };
  static constexpr std::uint32_t kNotQueued = std::numeric_limits<std::uint32_t>::max();
  // Everything the march keeps per vertex, in 16 bytes: one cache line holds four vertices'
  // states, where separate arrays cost a miss each.
  struct VertexState {
    double distance = std::numeric_limits<double>::infinity();
    std::uint32_t heap_position = kNotQueued;  // index in heap_, or kNotQueued
    std::uint8_t flags = kFar;
  };
  // Children per node of the queue: a 4-ary heap is half as deep as a binary one, and a node's
  // four children's keys share a cache line or two.
  static constexpr std::size_t kArity = 4;
  struct Entry {
    double key;
    VertexId vertex;
  };

  void SetState(VertexId v, std::uint8_t state) {
    std::uint8_t& flags = vertices_[v].flags;
    flags = static_cast<std::uint8_t>((flags & ~kStateMask) | state);
  }

  // Whether relaxing from a vertex at distance `from` may lower v. An accepted vertex already
  // at or below `from` cannot be lowered by a wave passing through the nearer vertex.
  template <bool kVisitAccepted>
  bool IsTarget(VertexId v, double from) const {
    const VertexState& state = vertices_[v];
    if ((state.flags & (kFrozen | kNotTarget)) != 0) return false;
    if ((state.flags & kStateMask) != kAccepted) return true;
    return kVisitAccepted && state.distance > from;
  }

  // Queues v with `key`, or moves it to `key` when it is queued already (one entry per vertex,
  // so the queue holds only the trial vertices).
  void Push(VertexId v, double key) {
    SetState(v, kTrial);
    std::uint32_t at = vertices_[v].heap_position;
    if (at == kNotQueued) {
      at = static_cast<std::uint32_t>(heap_.size());
      heap_.push_back({key, v});
    } else if (key > heap_[at].key) {
      heap_[at].key = key;
      SiftDown(at);
      return;
    }
    heap_[at].key = key;
    SiftUp(at);
  }
  void RemoveTop() {
    vertices_[heap_.front().vertex].heap_position = kNotQueued;
    const Entry last = heap_.back();
    heap_.pop_back();
    if (heap_.empty()) return;
    heap_.front() = last;
    SiftDown(0);
  }
  // Moves the entry at `at` towards the root while its parent's key is larger.
  void SiftUp(std::uint32_t at) {
    const Entry e = heap_[at];
    while (at > 0) {
      const std::uint32_t parent = static_cast<std::uint32_t>((at - 1) / kArity);
      if (!(e.key < heap_[parent].key)) break;
      heap_[at] = heap_[parent];
      vertices_[heap_[at].vertex].heap_position = at;
      at = parent;
    }
    heap_[at] = e;
    vertices_[e.vertex].heap_position = at;
  }
  // Moves the entry at `at` towards the leaves while a child's key is smaller.
  void SiftDown(std::uint32_t at) {
    const Entry e = heap_[at];
    const std::size_t size = heap_.size();
    while (true) {
      const std::size_t first = kArity * at + 1;
      if (first >= size) break;
      std::size_t best = first;
      const std::size_t end = std::min(first + kArity, size);
      for (std::size_t c = first + 1; c < end; ++c) {
        if (heap_[c].key < heap_[best].key) best = c;
      }
      if (!(heap_[best].key < e.key)) break;
      heap_[at] = heap_[best];
      vertices_[heap_[at].vertex].heap_position = at;
      at = static_cast<std::uint32_t>(best);
    }
    heap_[at] = e;
    vertices_[e.vertex].heap_position = at;
  }
  void Freeze(VertexId v, double value) {
    if (is_frozen(v) && vertices_[v].distance <= value) return;
    vertices_[v].flags |= kFrozen;
    vertices_[v].distance = value;
    Push(v, value);
  }

  Candidate TwoPoint(const StencilGeometry& g, VertexId p, VertexId q) const {
    const TriangleUpdate u = UpdateFromEdge(g, vertices_[p].distance, vertices_[q].distance, rule_);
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
  std::vector<VertexState> vertices_;
  std::vector<Entry> heap_;
};

}  // namespace geodesic
