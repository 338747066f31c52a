// Self-calibration of the faired fill against the visible surface next to the hole.
//
// A faired fill (hole_fill.h) is smooth, and a real surface carries detail (folds, scales,
// scan noise) that lengthens every path over it, so distances across the fill come out short
// by an amount that depends on the surface: a fraction of a percent on a smooth part, several
// percent on a detailed statue. An undershoot lets distance cross a hole too cheaply, which is
// worse than the detour it replaces. The shortfall is measured where the truth is known: on the
// visible surface beside the hole, a disk of the hole's size is removed virtually, filled the
// same way, and the distances across that fill are compared with the distances across the disk.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "absl/status/statusor.h"
#include "core/boundary_analysis.h"
#include "core/execution_context.h"
#include "core/hole_fill.h"
#include "core/triangle_mesh.h"

namespace geodesic {

struct FillStretchOptions {
  // Calibration disks measured per hole (fewer when the surface around has no room for them).
  int sites = 3;
  // Candidate centres tried before giving up on more sites.
  int max_attempts = 8;
  // The quantile of true / fill distance over all calibration pairs that becomes the factor:
  // 0.5 corrects the typical shortfall; higher values make crossing an upper bound on more of
  // the pairs, so a detailed surface, whose pairs spread widely, is crossed only where that
  // still gains. docs/algorithm.md has the trade-off measured for 0.4 to 0.9.
  double confidence = 0.5;
  // The factor never shortens the fill and never lengthens it by more than this.
  double max_factor = 1.5;
  // Its cancel hook is polled between the calibration's steps and inside its marches and fills;
  // its threads measure candidate disks ahead side by side, and each disk's marches. The factor
  // does not depend on the thread count.
  ExecutionContext execution;
  // Fair the calibration disks' fills exactly (HoleFillOptions::direct_solve), as the fills
  // that are marched on are.
  bool direct_solve_fills = false;
  // The disks' fills are laid out and faired like this (HoleFillOptions::shape), as the fills
  // they calibrate are.
  FillShapeOptions fill_shape;
};

struct FillStretch {
  // True distance over the fill's length on the calibration disks (median), in
  // [1, max_factor]; 1 when no disk could be measured.
  double factor = 1;
  int sites = 0;     // disks measured
  int attempts = 0;  // candidate disks tried: the sites and those that did not fit
};

// Disks are centred 1.5 hole radii (perimeter / 2 pi) from the rim, have the hole's radius, and
// must not touch any boundary; they are cut from a local copy of the surface within 3.5 radii of
// the rim, so the cost scales with the hole, not with the mesh. A surface with no room for a disk
// gives the factor 1; the only error is Cancelled, when options.execution.cancel fired.
// The surface with a calibration disk cut out, told without copying it (a copy of the
// surface would cost as much as the disk's measurement): the faces with a vertex in `inside`
// are flagged removed, and the disk's rim is the one boundary loop of what is left whose
// vertices were all interior before. It is traced from the same half-edge, in the same
// direction and with the same perimeter as AnalyzeMesh traces it on a copy without those faces,
// so a fill over it (with HoleFillOptions::absent_faces = removed) and every distance measured
// from it are those the copy gives.
struct DiskCut {
  std::vector<std::uint8_t> removed;  // per face of the surface
  BoundaryLoop rim;
};
// nullopt when the surface without those faces is not a valid mesh (no face left, or a vertex
// whose faces left form two fans), or has no such loop, or more than one.
std::optional<DiskCut> CutOutDisk(const TriangleMesh& surface, std::span<const VertexId> inside);

absl::StatusOr<FillStretch> MeasureFillStretch(const TriangleMesh& mesh, const BoundaryLoop& loop,
                                               const FillStretchOptions& options = {});

}  // namespace geodesic
