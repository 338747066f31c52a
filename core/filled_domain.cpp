#include "core/filled_domain.h"

#include <cmath>
#include <functional>
#include <numbers>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/parallel_for.h"
#include "core/status_macros.h"

namespace geodesic {
namespace {

// The total angle defect (2 pi minus the angles around it) of the fill's interior vertices (those
// after the rim's `rim_size`): the fill's own share of the patch's Gaussian curvature.
double InteriorCurvature(const HoleFill& fill, std::size_t rim_size) {
  std::vector<double> angle_sum(fill.positions.size(), 0.0);
  for (const Triangle& t : fill.triangles) {
    for (int k = 0; k < 3; ++k) {
      const Vec3& corner = fill.positions[t[k]];
      const Vec3 a = fill.positions[t[(k + 1) % 3]] - corner;
      const Vec3 b = fill.positions[t[(k + 2) % 3]] - corner;
      angle_sum[t[k]] += std::atan2(Norm(Cross(a, b)), Dot(a, b));
    }
  }
  double curvature = 0;
  for (std::size_t v = rim_size; v < angle_sum.size(); ++v) {
    curvature += 2 * std::numbers::pi - angle_sum[v];
  }
  return curvature;
}

// One loop's fill, made on its own so the loops can be filled and calibrated side by side:
// `hole` has everything but its place in the domain (first_vertex, first_face) and its
// calibration (stretch, calibration_sites); `fill` is set when the loop is filled. The only error
// is Cancelled.
struct LoopFill {
  DomainHole hole;
  std::optional<HoleFill> fill;
};

absl::StatusOr<LoopFill> FillLoop(const TriangleMesh& mesh, const MeshAnalysis& analysis,
                                  std::size_t loop, const FilledDomainOptions& options,
                                  const ExecutionContext& execution) {
  const BoundaryLoop& rim = analysis.boundary_loops[loop];
  LoopFill result;
  DomainHole& hole = result.hole;
  hole.loop = loop;
  double total_turning = 0;
  for (double t : RimTurningAngles(mesh, rim.vertices)) total_turning += t;
  hole.total_curvature = 2 * std::numbers::pi - total_turning;
  if (rim.vertices.size() < 3) {
    hole.open_reason = "the loop has fewer than 3 vertices";
    return result;
  }
  if (!options.fill_every_loop && !BoundsDiskLikeHole(total_turning)) {
    hole.open_reason = "its rim does not turn like the boundary of a disk";
    return result;
  }
  HoleFillOptions fill_options;
  // A disk spanning a rim of perimeter P has an area of at most P^2 / 4 pi. A rim so long that
  // such a disk could cover the whole mesh is not round: a long winding slot, or the border of
  // an open surface. The ring layout of hole_fill.h (star-shaped around the rim's centroid)
  // would span it with a membrane over the surface between its bends (measured on
  // bench/hole_scale's slot: a fill across the land, and a march 8.5 x plain FMM as label
  // correction chased the shortcuts it offered), so it is triangulated in its best-fit plane
  // instead; unless even that plane's patch would cover more than the share of the mesh a hole
  // may, which is the border of an open surface.
  if (rim.perimeter * rim.perimeter / (4 * std::numbers::pi) >
      4 * options.max_fill_area_fraction * analysis.total_area) {
    if (ProjectedRimArea(mesh, rim) > options.max_fill_area_fraction * analysis.total_area) {
      hole.open_reason =
          "its rim is too long for a hole in this mesh, and the plane it spans too large: the "
          "border of an open surface";
      return result;
    }
    fill_options.layout = FillLayout::kPlanar;
  }
  RETURN_IF_ERROR(execution.CheckNotCancelled("hole fill"));
  fill_options.max_vertices = options.max_fill_vertices;
  fill_options.direct_solve = true;
  fill_options.continuity = options.continuity;
  fill_options.shape = options.fill_shape;
  fill_options.execution = execution;
  absl::StatusOr<HoleFill> fill = FillHole(mesh, rim, fill_options);
  if (fill.ok() && options.reshape_fill) options.reshape_fill(rim, *fill);
  double fill_area = 0;
  if (fill.ok()) {
    // The fill alone must be a valid mesh (no degenerate triangle), or it is left out.
    absl::StatusOr<TriangleMesh> patch = TriangleMesh::Create(fill->positions, fill->triangles);
    if (!patch.ok()) {
      fill = patch.status();
    } else {
      fill_area = AnalyzeMesh(*patch).total_area;
    }
  }
  if (!fill.ok()) {
    if (absl::IsCancelled(fill.status())) return fill.status();
    hole.open_reason = absl::StrCat("its fill failed: ", fill.status().message());
    return result;
  }
  if (fill_area > options.max_fill_area_fraction * analysis.total_area) {
    hole.open_reason = absl::StrFormat(
        "its fill would cover %.0f %% of the mesh's area: the border of an open surface, not a "
        "hole in it",
        100 * fill_area / analysis.total_area);
    return result;
  }
  const std::size_t rim_size = rim.vertices.size();
  hole.filled = true;
  hole.vertex_count = fill->positions.size() - rim_size;
  hole.face_count = fill->triangles.size();
  hole.rim_crease = hole.total_curvature - InteriorCurvature(*fill, rim_size);
  hole.layout = fill_options.layout;
  result.fill = *std::move(fill);
  return result;
}

// Sets the hole's stretch from its calibration (fill_calibration.h). The only error is Cancelled.
absl::Status CalibrateLoop(const TriangleMesh& mesh, const BoundaryLoop& rim,
                           const FilledDomainOptions& options, const ExecutionContext& execution,
                           DomainHole& hole) {
  FillStretchOptions stretch_options;
  stretch_options.execution = execution;
  stretch_options.direct_solve_fills = true;
  stretch_options.fill_shape = options.fill_shape;
  stretch_options.confidence = options.calibration_quantile;
  ASSIGN_OR_RETURN(const FillStretch stretch, MeasureFillStretch(mesh, rim, stretch_options));
  hole.stretch = stretch.factor;
  hole.calibration_sites = stretch.sites;
  return absl::OkStatus();
}

}  // namespace

FilledDomain::FilledDomain(ExtendedMesh domain, const MarchingStencils& mesh_stencils,
                           std::vector<DomainHole> holes, std::vector<int> fill_hole_of_vertex)
    : domain_(std::move(domain)),
      stencils_(domain_, mesh_stencils),
      original_vertices_(domain_.base().num_vertices()),
      original_faces_(domain_.base().num_faces()),
      holes_(std::move(holes)),
      fill_hole_of_vertex_(std::move(fill_hole_of_vertex)) {}

absl::StatusOr<std::unique_ptr<const FilledDomain>> FilledDomain::Build(
    const FastMarchingSolver& mesh_solver, const MeshAnalysis& analysis,
    const FilledDomainOptions& options) {
  const TriangleMesh& mesh = mesh_solver.mesh();
  if (!(options.calibration_quantile >= 0 && options.calibration_quantile <= 1)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "the calibration quantile must lie in [0, 1], got %g", options.calibration_quantile));
  }
  // The loops are filled side by side, then the filled ones calibrated side by side (most of the
  // work, so the threads are shared among the loops that have one). Each loop's fill and factor
  // are its own, so the domain does not depend on the thread count.
  const std::size_t loops = analysis.boundary_loops.size();
  std::vector<LoopFill> fills(loops);
  RETURN_IF_ERROR(ParallelForSharing(
      loops, options.execution, [&](std::size_t loop, const ExecutionContext& execution) {
        ASSIGN_OR_RETURN(fills[loop], FillLoop(mesh, analysis, loop, options, execution));
        return absl::OkStatus();
      }));
  if (options.calibrate) {
    std::vector<std::size_t> filled;
    // The calibration measures disks of the hole's radius (its perimeter over 2 pi) beside it;
    // a rim too long to be round (FillLayout::kPlanar) has no such radius, and disks of it would
    // span the mesh.
    for (std::size_t loop = 0; loop < loops; ++loop) {
      if (fills[loop].fill.has_value() && fills[loop].hole.layout == FillLayout::kRings) {
        filled.push_back(loop);
      }
    }
    RETURN_IF_ERROR(ParallelForSharing(filled.size(), options.execution,
                                       [&](std::size_t i, const ExecutionContext& execution) {
                                         const std::size_t loop = filled[i];
                                         return CalibrateLoop(mesh, analysis.boundary_loops[loop],
                                                              options, execution, fills[loop].hole);
                                       }));
  }
  // The domain: the mesh's vertices and faces, then each filled loop's interior vertices and
  // faces in loop order, measured longer by the loop's stretch.
  const std::size_t n = mesh.num_vertices(), faces = mesh.num_faces();
  std::vector<Vec3> positions;
  std::vector<Triangle> triangles;
  std::vector<double> face_scale;
  std::vector<DomainHole> holes;
  std::vector<int> hole_of_vertex;
  for (std::size_t loop = 0; loop < loops; ++loop) {
    DomainHole& hole = fills[loop].hole;
    hole.first_vertex = static_cast<VertexId>(n + positions.size());
    hole.first_face = static_cast<FaceId>(faces + triangles.size());
    if (fills[loop].fill.has_value()) {
      const HoleFill& fill = *fills[loop].fill;
      const std::vector<VertexId>& rim = analysis.boundary_loops[loop].vertices;
      // Fill vertex i < rim size is rim vertex i; the others are appended to the domain.
      auto domain_vertex = [&](VertexId local) {
        return local < rim.size() ? rim[local]
                                  : static_cast<VertexId>(hole.first_vertex + (local - rim.size()));
      };
      for (std::size_t i = rim.size(); i < fill.positions.size(); ++i) {
        positions.push_back(fill.positions[i]);
        hole_of_vertex.push_back(static_cast<int>(holes.size()));
      }
      for (const Triangle& t : fill.triangles) {
        triangles.push_back({domain_vertex(t[0]), domain_vertex(t[1]), domain_vertex(t[2])});
        face_scale.push_back(hole.stretch);
      }
    }
    holes.push_back(std::move(hole));
  }
  // The two steps left (the domain, then its stencils) cannot stop half way; the build polls
  // before each.
  RETURN_IF_ERROR(options.execution.CheckNotCancelled("hole fill"));
  absl::StatusOr<ExtendedMesh> domain =
      ExtendedMesh::Create(mesh, std::move(positions), std::move(triangles), std::move(face_scale));
  if (!domain.ok()) {
    return absl::InternalError(
        absl::StrCat("the mesh with its holes filled is not valid: ", domain.status().message()));
  }
  RETURN_IF_ERROR(options.execution.CheckNotCancelled("hole fill"));
  return std::unique_ptr<const FilledDomain>(new FilledDomain(
      *std::move(domain), mesh_solver.stencils(), std::move(holes), std::move(hole_of_vertex)));
}

std::size_t FilledDomain::memory_bytes() const {
  return sizeof(*this) + domain_.memory_bytes() + stencils_.memory_bytes() +
         holes_.capacity() * sizeof(DomainHole) + fill_hole_of_vertex_.capacity() * sizeof(int);
}

}  // namespace geodesic
