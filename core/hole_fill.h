// Faired hole filling: a smooth triangulated patch that stands in for the surface a hole hides.
//
// The patch is a disk with the loop as its border. Its connectivity is a set of concentric rings
// stepping inward from the rim, each ring spaced like its own vertices, so the triangles match
// the rim's edge length (graded towards the centre when that would exceed a vertex budget, so a
// patch over a long loop stays small); a rim the rings would fold over is triangulated in its
// best-fit plane instead (FillLayout::kPlanar). Its shape minimises the umbrella energy (sum over
// the patch's interior and rim vertices of |x_v - mean of v's neighbours|^2) with the rim and the
// mesh vertices around it held fixed: a discrete thin plate, whose rim rows tie the patch's tangent
// plane to the surrounding surface, so the fill continues the surface's slope and bending into the
// hole (Liepa, "Filling holes in meshes", SGP 2003, uses the same energy).
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "absl/status/statusor.h"
#include "core/boundary_analysis.h"
#include "core/execution_context.h"
#include "core/triangle_mesh.h"

namespace geodesic {

// How a fill's vertices and triangles are laid out before fairing.
enum class FillLayout {
  // Concentric rings stepping inward from the rim (the default): needs a rim that is
  // star-shaped about its centroid, or rings spanning it fold over one another.
  kRings,
  // The rim projected to its best-fit plane and triangulated there (polygon_triangulation.h),
  // for a rim the rings would fold over (a winding slot), when it projects to a simple polygon.
  // Its points keep the rim's spacing within a budget of max_vertices or 4 times the rim,
  // whichever is larger. Measured worse than the rings on holes the rings can span (switching
  // every loop whose ring layout folds somewhere to it: setting B median 0.159 against 0.141),
  // so it is for the loops they cannot (FilledDomain uses it for the rims too long for rings).
  kPlanar,
};

// How far apart a fill's rings and their vertices are.
enum class FillSpacing {
  // The rim's mean edge length, measured in the disk the layout is drawn in (the rim unrolled by
  // arc length). A jagged rim is longer than the curve it follows, so its fill comes out finer
  // than the surface around it: 0.87 of the surface's edge length in the median of setting B.
  kRimArc,
  // The mean length of the surface's edges at the rim, in space: the fill as dense as the
  // surface it continues (Liepa 2003 refines to the surrounding edge density likewise).
  kSurroundingEdges,
};

// How the fairing's Laplacian weighs a vertex's neighbours.
enum class FairingWeights {
  // Every neighbour alike (the umbrella operator): it depends on the connectivity only, so a
  // layout finer than the surface around the rim steepens the fill's slope there and the fill
  // bulges (on a sphere 0.5 % outward at the default spacing, 5 % at half of it).
  kUniform,
  // Each edge by the cotangents of the angles opposite it (kept positive), the discrete
  // Laplace-Beltrami operator, as in Liepa 2003 and CGAL's fill: the fill's shape, not its
  // triangulation, decides where it bends, at any spacing. The weights are taken from the
  // initial layout and the surface's triangles around the rim, then once more from the faired
  // fill. Continuity 1 with direct_solve only.
  kCotangent,
};

// The geometry of a fill: how dense its layout is and what its fairing weighs.
struct FillShapeOptions {
  FillSpacing spacing = FillSpacing::kRimArc;
  // Multiplies the spacing: below 1 a finer fill (more vertices, up to max_vertices).
  double spacing_scale = 1;
  FairingWeights weights = FairingWeights::kUniform;
};

struct HoleFillOptions {
  // The rings keep the rim's spacing (a fill of about n^2 / 4 pi vertices for a loop of n)
  // while that stays within this many vertices; beyond it each ring inward is spaced wider than
  // the one outside it, by the smallest factor that fits. A finer fill measured better
  // (docs/algorithm.md, "The faired fill", has the measurements).
  std::size_t max_vertices = 4096;
  FillLayout layout = FillLayout::kRings;
  FillShapeOptions shape;
  // Conjugate-gradient stopping rule for the fairing: relative gradient norm and iteration cap.
  // Tighter settings measured no better and slower (docs/algorithm.md, "The faired fill").
  double fairing_tolerance = 1e-4;
  std::size_t max_fairing_iterations = 1000;
  // Solve the fairing exactly (a sparse Cholesky factorisation of the normal equations, Eigen)
  // instead of by conjugate gradients. The iterative solve stops far from the minimum on large
  // fills (its convergence slows with the square of the fill's diameter in vertices), which a
  // fill that is marched on cannot afford; the crossing tables keep the iterative solve their
  // measurements were made with.
  bool direct_solve = false;
  // How smoothly the fill joins the surface: 1 minimises its bending (a discrete thin plate,
  // L^2 x = 0, tangent planes continuous across the rim); 2 minimises the variation of its
  // bending (L^3 x = 0 with two rings of the surface fixed, curvature continuous across the
  // rim), so a fill over a curved part keeps curving like the surface around it. 2 requires
  // direct_solve.
  int continuity = 1;
  // Its cancel hook is polled between fairing iterations and between the fill's marches (the
  // fill then returns Cancelled); its threads run the marches on the fill side by side.
  ExecutionContext execution;
  // Per face of the mesh, non-zero where the face is treated as absent: the fill spans a hole
  // cut out of the mesh virtually (a calibration disk, fill_calibration.h), and the fairing
  // holds fixed only the surface that is left around its rim. Empty: every face is present.
  // When given, one entry per face.
  std::span<const std::uint8_t> absent_faces;
};

struct HoleFill {
  // The patch: vertices 0 .. n-1 are the loop's vertices in loop order (at their mesh
  // positions), the rest lie inside the hole.
  std::vector<Vec3> positions;
  std::vector<Triangle> triangles;
  std::size_t fairing_iterations = 0;  // conjugate-gradient iterations the fairing took
};

// InvalidArgument for a loop of fewer than 3 vertices or with zero perimeter, or options that do
// not go together (continuity 2 with cotangent weights or without direct_solve, cotangent
// weights without direct_solve, a spacing scale that is not positive), or a planar layout the rim
// does not allow (FillLayout::kPlanar); Cancelled when options.execution.cancel fired.
absl::StatusOr<HoleFill> FillHole(const TriangleMesh& mesh, const BoundaryLoop& loop,
                                  const HoleFillOptions& options = {});

// The area of the loop projected to its best-fit plane (half the norm of Newell's normal): what
// a planar layout of its fill covers before fairing.
double ProjectedRimArea(const TriangleMesh& mesh, const BoundaryLoop& loop);

// True when loop positions i and j of a loop of n vertices are at least a quarter of the loop
// apart: the pairs whose shortest path crosses the hole rather than following its rim, which is
// where a crossing model is measured.
inline bool AcrossTheLoop(std::size_t i, std::size_t j, std::size_t n) {
  const std::size_t apart = i < j ? std::min(j - i, n - (j - i)) : std::min(i - j, n - (i - j));
  return 4 * apart >= n;
}

// The distances between the loop's vertices across its faired fill, row-major n x n: fast
// marching on the fill from every rim vertex, symmetrised by taking the shorter of the two
// directions. InvalidArgument when the fill fails or is degenerate, Cancelled when
// options.execution.cancel fired.
absl::StatusOr<std::vector<double>> FillCrossingDistances(const TriangleMesh& mesh,
                                                          const BoundaryLoop& loop,
                                                          const HoleFillOptions& options = {});
// Only the rows of loop positions `from` (row k, at [k * n], holds the distances from loop vertex
// from[k] to every loop vertex), not symmetrised: n / from.size() times cheaper.
absl::StatusOr<std::vector<double>> FillDistancesFrom(const TriangleMesh& mesh,
                                                      const BoundaryLoop& loop,
                                                      std::span<const std::size_t> from,
                                                      const HoleFillOptions& options = {});

}  // namespace geodesic
