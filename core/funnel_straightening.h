// The shortest path through a corridor of faces (a strip, gradient_trace.h), pulled taut: the
// strip is unfolded into the plane face by face, and the funnel algorithm (Lee and Preparata;
// the "simple stupid funnel" form) finds the shortest polyline from the start to the end
// inside it, which bends only at corners of the strip. Where it bends at a vertex whose other
// side is shorter (less than pi of surface there), the corridor is re-routed around that side
// and the funnel run again, as edge-flip shortening would (Sharp and Crane 2020, "You Can Find
// Geodesic Paths in Triangle Meshes by Just Flipping Edges"), until no bend can be shortened.
// The result is then a geodesic away from the vertices it passes, locally shortest at them.
//
// A path through the strip is a path on the surface, so its length is never below the
// geodesic distance (within round-off); docs/benchmarks.md measures how close it comes.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

#include "absl/status/statusor.h"
#include "core/extended_mesh.h"
#include "core/surface_point.h"
#include "core/triangle_mesh.h"

namespace geodesic {

struct StraighteningOptions {
  // Re-routings around a vertex at most (each shortens the path); 0 keeps the corridor the
  // descent found.
  int max_reroutes = 256;
};

struct StraightPath {
  // From the start to the end; each point with the face the segment ending at it lies on (the
  // first: the corridor's first face). No two consecutive points coincide.
  std::vector<FacePoint> points;
  // In the surface's metric: a face's length in space times its scale (face_layout.h
  // FaceScale; 1 on a mesh's own faces, a fill's calibration stretch on a fill).
  double length = 0;
  int reroutes = 0;              // re-routings made
  std::vector<FaceId> corridor;  // the corridor the path runs in, after the re-routings
};

// `corridor`: consecutive faces share an edge; `start` lies on its first face, `end` on its
// last. `field` (one value per vertex) only says which faces a re-routing may use: those with
// every corner finite. InvalidArgument when the corridor is empty or does not join up.
absl::StatusOr<StraightPath> StraightenInCorridor(
    const TriangleMesh& mesh, std::span<const double> field, std::vector<FaceId> corridor,
    const SurfacePoint& start, const SurfacePoint& end, const StraighteningOptions& options = {});
absl::StatusOr<StraightPath> StraightenInCorridor(
    const ExtendedMesh& mesh, std::span<const double> field, std::vector<FaceId> corridor,
    const SurfacePoint& start, const SurfacePoint& end, const StraighteningOptions& options = {});

}  // namespace geodesic
