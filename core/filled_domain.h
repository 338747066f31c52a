// The marching domain of hole-aware distance: the mesh with every disk-like hole filled by a
// faired patch (hole_fill.h), marched as one triangle mesh but stored as the mesh's own arrays
// and stencils plus the fills (extended_mesh.h).
//
// Instead of tabulating a crossing distance for every pair of rim vertices (n^2 per loop), a
// query marches across the fills themselves: the wave enters a fill along the whole rim and
// leaves it with its direction, one march over a few percent more vertices whatever the size
// of the holes. The mesh's vertices keep their indices (0 .. original_vertices() - 1) and come
// first; the fills' interior vertices follow, hole by hole, and are never output.
#pragma once

#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/boundary_analysis.h"
#include "core/execution_context.h"
#include "core/extended_mesh.h"
#include "core/fast_marching.h"
#include "core/fill_calibration.h"
#include "core/hole_fill.h"
#include "core/triangle_mesh.h"

namespace geodesic {

struct FilledDomainOptions {
  // A fill's vertex budget: beyond it the rings are spaced wider towards the centre
  // (hole_fill.h), so a fill stays small whatever its rim.
  std::size_t max_fill_vertices = 4096;
  // How smoothly a fill joins the surface (HoleFillOptions::continuity): 1 continues the
  // surface's tangent plane into the hole (a thin plate); 2 also its curvature. 2 measured a
  // lower median on the shared meshes (setting B median E_hole ratio 0.144 against 0.174, the
  // same mean) but bulges out of a sphere by 3-30 % where 1 stays within 2.5 %
  // (docs/algorithm.md), so 1 is the default.
  int continuity = 1;
  // The fills' layout and fairing weights (HoleFillOptions::shape), the calibration's fills
  // alike. Uniform weights at 0.75 of the rim's arc spacing measured best among the variants
  // tried, on the shared meshes and on twelve meshes none of the choices was tuned on
  // (docs/algorithm.md, "Fill geometry" and "Meshes held out").
  FillShapeOptions fill_shape{.spacing_scale = 0.75};
  // Fill every loop of at least 3 vertices. False: only those whose rim turns like a disk's
  // boundary (BoundsDiskLikeHole), which keeps two rims of a cut through a tube from being
  // capped, but also leaves open the holes over very curved or wrinkled parts, whose rims turn
  // far from 2 pi.
  bool fill_every_loop = true;
  // A loop whose fill would cover more than this fraction of the mesh's area is left open: it
  // is the border of an open surface (a scan's outer edge, a cut-off half), not a hole in it.
  double max_fill_area_fraction = 0.25;
  // Lengthen each fill by the shortfall a fill of the same kind shows on the visible surface
  // beside its hole (fill_calibration.h), as a metric on the fill's faces: a faired fill is
  // smoother than the surface it stands in for, and fast marching runs shorter on its regular
  // triangles than on the mesh's, so distances across it come out short. Off by default: at the
  // default spacing the fill is no longer short where the calibration would see it (the same
  // numbers with or without it on the shared meshes, slightly worse with it on the held-out
  // ones), and it costs about 5 plain marches of the mesh on the first query (docs/algorithm.md).
  bool calibrate = false;
  // The quantile of true / fill distance over the calibration pairs that becomes the factor
  // (FillStretchOptions::confidence). A low quantile keeps the shortfall nearly every pair
  // shows (the fill's systematic one) and leaves out the detail that only some pairs cross,
  // which the hole's own surface need not have: 0.25 measured a lower median than the pairs'
  // median (setting B 0.144 against 0.171, docs/algorithm.md).
  double calibration_quantile = 0.25;
  // Its cancel hook is polled between the holes and inside each fill and calibration; its threads
  // fill and calibrate the holes side by side (and share each hole's calibration when there are
  // fewer holes than threads). The domain does not depend on the thread count.
  ExecutionContext execution;
  // A measurement seam, empty in the product: when set, it is called on each fill after its
  // fairing, before the fill joins the domain (for different loops at once, from the build's
  // threads), and may move the fill's interior vertices (those after the rim's). The fill is
  // checked as usual afterwards. bench/accuracy_harness --oracle-fill moves the fills onto the
  // surface the punch removed, to measure what knowing the hidden shape would be worth.
  std::function<void(const BoundaryLoop& rim, HoleFill& fill)> reshape_fill;
};

// One boundary loop of the mesh, filled or left open.
struct DomainHole {
  std::size_t loop = 0;  // index in MeshAnalysis::boundary_loops
  bool filled = false;
  // Why the loop was left open (empty when filled): not disk-like, or its fill failed.
  std::string open_reason;
  // 2 pi minus the rim's total turning: the total Gaussian curvature of the missing patch
  // (Gauss-Bonnet), in steradians. NaN when the loop is too short to have one.
  double total_curvature = 0;
  // The fill's interior vertices [first_vertex, first_vertex + vertex_count) and faces
  // [first_face, first_face + face_count) in the domain.
  VertexId first_vertex = 0;
  std::size_t vertex_count = 0;
  FaceId first_face = 0;
  std::size_t face_count = 0;
  // The factor the fill's faces are measured longer by, and the calibration disks it was
  // measured on (0: none fitted beside the hole, or calibration off; the factor is then 1).
  double stretch = 1;
  int calibration_sites = 0;
  // The part of total_curvature that the fill leaves on its rim, in steradians: total_curvature
  // minus the angle defects of the fill's interior vertices (Gauss-Bonnet on the fill). A fill
  // that continued the surface's tangent planes would carry the patch's curvature inside; a
  // positive crease is a convex fold along the rim, a fill lying flatter than the surface around
  // it, whose crossings come out short. 0 for a loop left open.
  double rim_crease = 0;
  // How the fill was laid out (hole_fill.h): rings, or, for a rim too long to be round, a
  // triangulation in its best-fit plane.
  FillLayout layout = FillLayout::kRings;
};

class FilledDomain {
 public:
  // Fills every disk-like loop of `analysis` (which must describe the solver's mesh). The
  // domain reads the solver's mesh and stencils in place: the solver must outlive it. A loop
  // whose fill fails is left open and says why; Cancelled when options.execution.cancel fired.
  static absl::StatusOr<std::unique_ptr<const FilledDomain>> Build(
      const FastMarchingSolver& mesh_solver, const MeshAnalysis& analysis,
      const FilledDomainOptions& options = {});

  // The mesh with its fills, and its marching stencils, as a march sees them.
  const ExtendedMesh& mesh() const { return domain_; }
  const ExtendedStencils& stencils() const { return stencils_; }
  // The same as one TriangleMesh (a full copy; the fills' faces measured with their stretch).
  absl::StatusOr<TriangleMesh> FilledMesh() const { return domain_.ToMesh(); }
  std::size_t original_vertices() const { return original_vertices_; }
  std::size_t original_faces() const { return original_faces_; }
  // One entry per boundary loop, in the order of MeshAnalysis::boundary_loops.
  const std::vector<DomainHole>& holes() const { return holes_; }
  // For each domain vertex: the hole (index into holes()) whose fill it belongs to, or -1 for
  // the mesh's own vertices.
  int hole_of_vertex(VertexId v) const {
    return v < original_vertices_ ? -1 : fill_hole_of_vertex_[v - original_vertices_];
  }

  // Bytes held beyond the original mesh and its stencils: the fills, what they change in the
  // stencils, and the bookkeeping.
  std::size_t memory_bytes() const;

  FilledDomain(const FilledDomain&) = delete;
  FilledDomain& operator=(const FilledDomain&) = delete;

 private:
  FilledDomain(ExtendedMesh domain, const MarchingStencils& mesh_stencils,
               std::vector<DomainHole> holes, std::vector<int> fill_hole_of_vertex);

  ExtendedMesh domain_;
  ExtendedStencils stencils_;
  std::size_t original_vertices_ = 0;
  std::size_t original_faces_ = 0;
  std::vector<DomainHole> holes_;
  std::vector<int> fill_hole_of_vertex_;
};

}  // namespace geodesic
