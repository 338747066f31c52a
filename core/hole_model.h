// Models of the surface missing inside a hole, used to carry distance across it.
//
// A hole (a boundary loop bounding a disk-like gap) hides the part of the surface that shortest
// paths on the complete surface would cross. The open-boundary solver needs, for two vertices p
// and q of the same loop, an estimate of the distance between them across the missing patch.
#pragma once

#include <atomic>
#include <cstddef>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/boundary_analysis.h"
#include "core/built_once.h"
#include "core/execution_context.h"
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
  // The hole filled with a faired patch (hole_fill.h) and the distance measured on it by fast
  // marching from every rim vertex, lengthened by the shortfall of such a fill measured on the
  // visible surface beside the hole (fill_calibration.h). Sees the rim's whole shape and the
  // slope of the surface around it, not just two ends. Loops longer than the table limit, or
  // whose fill fails, use the conservative model instead.
  kFairedFill,
  // The holes filled with faired patches (hole_fill.h, solved exactly) that the march crosses
  // itself, as part of one domain (filled_domain.h): no pairwise table, any hole size, and the
  // wave leaves a fill with its direction instead of restarting from rim vertices. Not a
  // HoleModel: OpenBoundarySolver keeps the domain.
  kMarchedFill,
};

class HoleModel {
 public:
  // `mesh` must outlive the model: the faired fill reads it when that table is first needed.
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

  // Estimated distance across the missing patch between loop positions i and j. The
  // conservative and faired-fill models are tabulated for loops of up to 1024 vertices (8 MiB
  // each), so a query pays a lookup where it would evaluate several inverse trigonometric
  // functions or march the fill. A table is built by BuildTable or else by the first call that
  // needs it (thread-safe either way).
  double PatchDistance(std::size_t i, std::size_t j, PatchModel model) const;
  // Builds the table of `model` unless it is built already; a no-op for the models that are not
  // tabulated and for loops over the table limit. Concurrent callers wait for one build. The
  // faired fill's table takes a few to a few hundred milliseconds (hole size), so it is built on
  // first need, not with the mesh. Cancelled when `execution`'s cancel hook fires first, while
  // building or waiting for another caller's build; the table is then left for the next caller
  // to build. The faired fill's marches run on its threads; the table does not depend on them.
  absl::Status BuildTable(PatchModel model, const ExecutionContext& execution = {}) const;
  // True once the table of `model` is built (false for the models that are not tabulated).
  bool HasTable(PatchModel model) const;
  // Row i of the built table of `model` (PatchDistance(i, j, model) at [j]); nullptr while
  // HasTable(model) is false.
  const double* TableRow(std::size_t i, PatchModel model) const;
  // The factor the faired fill's distances were lengthened by (fill_calibration.h); 1 until
  // that model's table is built.
  double fill_stretch() const { return fill_stretch_.load(std::memory_order_relaxed); }
  // The calibration disks that factor was measured on: 0 until that table is built, and where
  // no disk fits beside the hole (or the fill failed).
  int fill_calibration_sites() const { return fill_sites_.load(std::memory_order_relaxed); }
  // The loop position of a vertex of this loop.
  std::size_t PositionOf(VertexId v) const;

  // Includes one table at its full size, built or not yet (the one the default options' queries
  // build), and a second one once it is built.
  std::size_t memory_bytes() const;

 private:
  double IntrinsicCapDistance(std::size_t i, std::size_t j) const;
  double NormalArcDistance(std::size_t i, std::size_t j) const;
  double TangentHingeDistance(std::size_t i, std::size_t j) const;
  double ConservativeDistance(std::size_t i, std::size_t j) const;
  // Row-major n x n tables: ConservativeDistance, and the crossing distances on the faired fill
  // (the conservative ones if the fill fails; Cancelled only when the cancel hook fired).
  std::vector<double> ConservativeTable() const;
  absl::StatusOr<std::vector<double>> FairedFillTable(const ExecutionContext& execution) const;

  std::vector<VertexId> vertices_;
  double perimeter_ = 0;                     // the loop's, as given
  std::vector<double> layout_x_, layout_y_;  // planar layout of the loop (intrinsic model)
  std::vector<Vec3> positions_, normals_;    // embedding at the loop (extrinsic model)
  double total_curvature_ = 0;
  double cap_radius_ = 0;  // radius of curvature of the cap; 0 for a flat patch
  // A model's distance (i, j) at [i * n + j], built once, on first need, for loops short enough
  // to tabulate (tabulated_).
  using Table = BuiltOnce<std::vector<double>>;
  const Table* TableOf(PatchModel model) const;  // nullptr when `model` is not tabulated here
  std::size_t TableCount() const;                // tables counted by memory_bytes (1 or 2)

  const TriangleMesh* mesh_;  // for the faired fill, made when its table is first needed
  bool tabulated_ = false;
  Table conservative_table_, faired_fill_table_;
  mutable std::atomic<double> fill_stretch_{1.0};
  mutable std::atomic<int> fill_sites_{0};
  bool usable_ = false;
};

}  // namespace geodesic
