// What knowing the surface a hole hides would be worth: a measurement, not a method.
//
// A punched hole removes a known part of the closed mesh. This oracle moves each fill's interior
// vertices onto their closest points of that removed surface, so a march across the fill sees
// the true shape at the fill's own triangulation; optionally the move is low-passed first, to
// ask how much of the true shape, from its coarsest features down, a fill would have to predict.
// bench/accuracy_harness --oracle-fill uses it (FilledDomainOptions::reshape_fill); CGAL's AABB
// tree finds the closest points, so it is benchmark-only like the CGAL fill.
#pragma once

#include <memory>
#include <span>

#include "core/boundary_analysis.h"
#include "core/hole_fill.h"
#include "core/triangle_mesh.h"

namespace geodesic::bench {

class HiddenSurfaceOracle {
 public:
  // `closed` is the mesh before punching, `punched` the mesh with holes and `original_vertex`
  // its vertex map to `closed` (hole_punching.h). The hidden surface is every face of `closed`
  // that `punched` does not keep.
  HiddenSurfaceOracle(const TriangleMesh& closed, const TriangleMesh& punched,
                      std::span<const VertexId> original_vertex);
  ~HiddenSurfaceOracle();
  HiddenSurfaceOracle(const HiddenSurfaceOracle&) = delete;
  HiddenSurfaceOracle& operator=(const HiddenSurfaceOracle&) = delete;

  // Moves every interior vertex of `fill` (after the rim's) by its offset to the closest point
  // of the hidden surface, each offset first replaced `smoothing` times by the mean of its
  // neighbours' in the fill (the rim's offsets held at zero): 0 puts the fill on the hidden
  // surface, more keeps only its coarser shape. Safe to call from several threads at once.
  void Reshape(const BoundaryLoop& rim, int smoothing, HoleFill& fill) const;

  // How far `p` lies from the hidden surface (+inf when the punch removed no face).
  double DistanceTo(const Vec3& p) const;

 private:
  struct Tree;
  std::unique_ptr<Tree> tree_;
};

}  // namespace geodesic::bench
