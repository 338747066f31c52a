// The descent of a distance field from a surface point to its nearest source: the path that
// follows minus the gradient of the field, linear on each face, from face to face, until it
// reaches a face that holds a source. What it gives is a corridor, the strip of faces it
// crossed, for the straightening (funnel_straightening.h) to pull taut; its own polyline is
// only as straight as the field is smooth.
//
// The descent never climbs (on a face it moves against the gradient; where both faces of an
// edge push towards it, it slides along the edge to its lower end; from a vertex it leaves into
// the steepest face or down the steepest edge), so it cannot loop on a field whose only minima
// are the sources. A field with another local minimum (fast marching's are rare and tiny) is
// left by the lowest neighbour not visited yet, and the walk is bounded: it ends, one way or
// the other, in at most max_steps steps.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

#include "absl/status/statusor.h"
#include "core/extended_mesh.h"
#include "core/surface_point.h"
#include "core/triangle_mesh.h"

namespace geodesic {

struct GradientTraceOptions {
  // Steps (face crossings and vertex moves) before the walk gives up with Internal; 0: four per
  // face of the surface, plus 64.
  std::size_t max_steps = 0;
};

struct GradientTrace {
  // Consecutive faces share an edge and no face appears twice (loops the descent made are cut
  // out); the first holds the start, the last the source reached.
  std::vector<FaceId> corridor;
  // The descent's own polyline, from the start to the source: each point with the face that
  // the segment ending at it lies on (the first: a face holding the start).
  std::vector<FacePoint> points;
  std::size_t source = 0;  // index of the source reached
};

// `field` has one value per vertex of `mesh` (+inf where unreached); the sources and `start`
// must lie on the mesh and the field be finite at `start`. Faces with an unreached corner are
// never entered. Internal when the walk ends nowhere (it met no source within max_steps, or
// found no way down).
absl::StatusOr<GradientTrace> TraceFieldGradient(const TriangleMesh& mesh,
                                                 std::span<const double> field,
                                                 const SurfacePoint& start,
                                                 std::span<const SurfacePoint> sources,
                                                 const GradientTraceOptions& options = {});
absl::StatusOr<GradientTrace> TraceFieldGradient(const ExtendedMesh& mesh,
                                                 std::span<const double> field,
                                                 const SurfacePoint& start,
                                                 std::span<const SurfacePoint> sources,
                                                 const GradientTraceOptions& options = {});

}  // namespace geodesic
