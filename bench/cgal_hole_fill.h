// The hole-filling baseline: every boundary loop filled with CGAL's
// Polygon_mesh_processing::triangulate_refine_and_fair_hole (default parameters, one call per
// loop), which is what a user assembles to get distances "as if the holes were not there":
// fill, then run plain fast marching on the filled mesh. Benchmark-only (CGAL is GPL and stays
// out of the product).
#pragma once

#include <cstddef>
#include <span>
#include <vector>

#include "absl/status/statusor.h"
#include "core/surface_point.h"
#include "core/triangle_mesh.h"

namespace geodesic::bench {

struct CgalFilledMesh {
  // The mesh's vertices first, in order, then the fills' new vertices.
  TriangleMesh mesh;
  std::size_t original_vertices = 0;
  std::size_t loops_filled = 0;
  std::size_t loops_failed = 0;  // loops CGAL's triangulation gave up on (left open)
  double fill_ms = 0;            // the CGAL calls alone
};

// FailedPrecondition when CGAL cannot build a halfedge mesh from `mesh` (faces not consistently
// oriented); a loop CGAL cannot triangulate stays open and is counted.
absl::StatusOr<CgalFilledMesh> FillHolesWithCgal(const TriangleMesh& mesh);

// The baseline's answer: plain fast marching from `sources` (on the mesh's own vertices and
// faces, which the filled mesh keeps with their numbers) across the mesh filled by
// FillHolesWithCgal, read at the mesh's vertices.
absl::StatusOr<std::vector<double>> MarchOnCgalFill(const TriangleMesh& mesh,
                                                    std::span<const SurfacePoint> sources);
// The same across a mesh FillHolesWithCgal has filled already.
absl::StatusOr<std::vector<double>> MarchOnCgalFill(const CgalFilledMesh& filled,
                                                    std::span<const SurfacePoint> sources);

}  // namespace geodesic::bench
