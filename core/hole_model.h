// Models of the surface missing inside a hole, used to carry distance across it.
//
// A hole (a boundary loop bounding a disk-like gap) hides the part of the surface that shortest
// paths on the complete surface would cross. The open-boundary solver needs, for two vertices p
// and q of the same loop, an estimate of the distance between them across the missing patch.
#pragma once

#include <cstddef>
#include <mutex>
#include <vector>

#include "core/boundary_analysis.h"
#include "core/triangle_mesh.h"

namespace geodesic {

enum class PatchModel {
  // No model: nothing crosses a hole; only the boundary rules of the march apply.
  kNone,
  // Intrinsic: the loop laid out in the plane from its edge lengths and turning angles, the
  // missing patch a cap of constant curvature whose total curvature comes from Gauss-Bonnet.
  // Uses nothing but the metric of the mesh, so it is invariant under isometric bending.
  kIntrinsicCap,
  // Extrinsic: the circular arc through p and q that meets the surface's tangent planes at
  // both ends at the same angle (exact on spheres and cylinders, the chord on planes). Uses the
  // embedding (vertex normals), so it sees folds the metric of the rim cannot tell.
  kNormalArc,
  // Extrinsic, conservative: the shortest path from p to q through the two tangent planes
  // (over the line where they meet), exact across a crease and never shorter than the arc;
  // where the planes are nearly parallel it is the arc.
  kTangentHinge,
  // The largest of the intrinsic cap and the tangent hinge: crossing is never made cheaper than
  // either model says.
  kConservative,
};

class HoleModel {
 public:
  HoleModel(const TriangleMesh& mesh, const BoundaryLoop& loop);
  HoleModel(const HoleModel&) = delete;
  HoleModel& operator=(const HoleModel&) = delete;

  // False when the loop does not bound a disk-like hole (e.g. one of the two rims of a cut
  // through a tube, whose turning angles sum to about 0), or when it has more than 4096
  // vertices (crossing costs O(n^2)); such loops are never crossed.
  bool usable() const { return usable_; }
  const std::vector<VertexId>& vertices() const { return vertices_; }
  // 2 pi minus the rim's total turning: the total Gaussian curvature of the missing patch.
  double total_curvature() const { return total_curvature_; }

  // Estimated distance across the missing patch between loop positions i and j. The default
  // model's values are tabulated for loops of up to 1024 vertices (8 MiB), so a query pays a
  // lookup where it would evaluate several inverse trigonometric functions. The table is filled
  // by FillTable or else by the first query that needs it (thread-safe either way).
  double PatchDistance(std::size_t i, std::size_t j, PatchModel model) const;
  // Fills the default model's table now (once; later calls return at once).
  void FillTable() const;
  // The loop position of a vertex of this loop.
  std::size_t PositionOf(VertexId v) const;

  // Includes the table of the default model at its full size, filled or not yet.
  std::size_t memory_bytes() const;

 private:
  double IntrinsicCapDistance(std::size_t i, std::size_t j) const;
  double NormalArcDistance(std::size_t i, std::size_t j) const;
  double TangentHingeDistance(std::size_t i, std::size_t j) const;
  double ConservativeDistance(std::size_t i, std::size_t j) const;

  std::vector<VertexId> vertices_;
  std::vector<double> layout_x_, layout_y_;  // planar layout of the loop (intrinsic model)
  std::vector<Vec3> positions_, normals_;    // embedding at the loop (extrinsic model)
  double total_curvature_ = 0;
  double cap_radius_ = 0;  // radius of curvature of the cap; 0 for a flat patch
  // ConservativeDistance(i, j) at [i * n + j]; filled once, on first use, for loops short
  // enough to tabulate (tabulated_).
  bool tabulated_ = false;
  mutable std::once_flag table_filled_;
  mutable std::vector<double> conservative_table_;
  bool usable_ = false;
};

}  // namespace geodesic
