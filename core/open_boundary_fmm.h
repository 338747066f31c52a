// Open-boundary fast marching: geodesic distance that propagates across holes.
//
// Implements "Geodesic Distance Propagation Across Open Boundaries": on a mesh with holes the
// plain FMM bends every path around the holes, overestimating distance in their "shadow". By
// default (PatchModel::kMarchedFill) the holes are filled (filled_domain.h) and one march in
// distance order crosses the fills, clamped to the plain FMM reference field D1 afterwards; the
// paper's method, selectable beside it, starts from D1 and re-marches the shadow with
//   1. boundary vertices only receiving: a boundary vertex never acts as the pivot of a
//      point-source restart, so the wave continues straight past the rim (at the holes the
//      default leaves open too);
//   2. bidirectional propagation across the missing patch: values on the rim are predicted
//      from the rest of the rim through a model of the missing patch (a faired fill of the
//      hole, calibrated on the surface beside it, among others);
//   3. the blended priority lambda * D1 + (1 - lambda) * D.
// docs/algorithm.md gives the reading of the paper implemented here and the measurements behind
// every choice. On a mesh without boundary the result equals the reference bit for bit.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <numbers>
#include <span>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/boundary_analysis.h"
#include "core/built_once.h"
#include "core/execution_context.h"
#include "core/fast_marching.h"
#include "core/filled_domain.h"
#include "core/hole_model.h"
#include "core/surface_point.h"

namespace geodesic {

struct OpenBoundaryOptions {
  // Weight of the reference field in the queue priority of the paper's shadow re-march (the
  // models other than kMarchedFill), in [0, 1] (NaN rejected). The marched fill corrects its
  // labels to convergence in distance order and does not read it (docs/algorithm.md).
  double lambda = 0.5;
  // How distance crosses a hole (hole_model.h). The default marches across the holes' fills
  // (filled_domain.h); the other models predict the rest of a rim from each known rim vertex
  // through a pairwise model of the missing patch; kNone keeps only the boundary rule.
  PatchModel patch_model = PatchModel::kMarchedFill;
  // kMarchedFill: filled holes whose missing patch has more total Gaussian curvature than this
  // (absolute value, steradians) are not crossed. No gate by default: with the
  // curvature-continuous fill every gate tried made setting B worse (docs/algorithm.md).
  double max_filled_curvature = kInfinity;
  // kMarchedFill: filled holes whose fill leaves more of the patch's curvature than this on its
  // rim (DomainHole::rim_crease, steradians) are not crossed: the fill lies flatter than the
  // surface around it (a lid over a bump), and crossing it is a shortcut the surface does not
  // have. 2 pi, a hemisphere's worth of curvature folded into the rim, by default.
  double max_fill_crease = 2 * std::numbers::pi;
  // The pairwise models: holes whose missing patch has more total Gaussian curvature than this (in
  // absolute value, steradians, from Gauss-Bonnet on the rim) are not crossed: over a tip or a deep
  // fold every model undershoots the true distance. The exception is a saddle (negative curvature)
  // crossed with the faired fill once its calibration has measured the fill on the surface beside
  // the hole (at least one disk). docs/algorithm.md has the measurements.
  double max_patch_curvature = 1.5;
  // False: saddles beyond max_patch_curvature are not crossed either, calibrated or not (the
  // strict gate, measured worse in docs/algorithm.md).
  bool cross_calibrated_saddles = true;
  double max_distance = kInfinity;
  // Its threads build what a query is the first to need: the filled domain, or the crossing
  // tables (the holes' tables side by side, and within a table its marches and its calibration
  // disks). Neither, and so the field, depends on the thread count; a march itself is
  // single-threaded (Compute without a reference runs the reference beside the domain's march).
  ExecutionContext execution;
};

// InvalidArgument unless 0 <= lambda <= 1 (NaN included): the one check of lambda, whichever
// layer a query enters by.
absl::Status ValidateLambda(double lambda);

struct OpenBoundaryField {
  // Per vertex; never above the reference, never below the straight-line distance to the
  // nearest source, +inf exactly where the reference is +inf.
  std::vector<double> distance;
  // Per vertex, 1 in the shadow region (the part of the reference shaped by the holes), which
  // is the only part re-marched.
  std::vector<std::uint8_t> shadow;
  std::size_t shadow_count = 0;
  std::size_t corrected_count = 0;  // vertices whose value dropped below the reference
  std::size_t unreached_count = 0;
  // The holes whose rim this query's shadow reaches: how many distance crossed, and for each
  // one it did not cross, why (its loop index, size and the reason), so a caller knows where
  // the field still bends around a hole.
  std::size_t holes_crossed = 0;
  std::vector<std::string> holes_left_open;
  // PatchModel::kMarchedFill on a mesh with boundary: the marched value of every fill vertex of
  // the filled domain, in the domain's order (domain vertex mesh.num_vertices() + i), +inf on
  // the fills of holes this query does not cross. With `distance` it is the field on the whole
  // domain, which a path across a hole descends (geodesic_path.h). Empty otherwise.
  std::vector<double> fill_distance;
};

// A plain FMM reference field and the open-boundary field computed from it.
struct ReferenceAndField {
  DistanceField reference;
  OpenBoundaryField field;
};

// Per mesh: the hole models (one per boundary loop). Compute is const and thread-safe.
class OpenBoundarySolver {
 public:
  // Both arguments must outlive the solver and describe the same mesh. `domain_options` shape
  // the filled domain (PatchModel::kMarchedFill), built once per mesh on first need.
  OpenBoundarySolver(const FastMarchingSolver& fmm, const MeshAnalysis& analysis,
                     FilledDomainOptions domain_options = {});

  // `reference` must be FastMarchingSolver::Compute for the same sources and max_distance with
  // the default update rule; it can be reused across lambda values.
  // InvalidArgument for bad sources, lambda outside [0, 1] or NaN, or a reference of the wrong
  // size; Cancelled when options.execution.cancel fired.
  absl::StatusOr<OpenBoundaryField> Compute(std::span<const SurfacePoint> sources,
                                            const DistanceField& reference,
                                            const OpenBoundaryOptions& options = {}) const;

  // Computes the reference itself (FastMarchingSolver::Compute with options.max_distance), and
  // the field from it. The filled domain's march (PatchModel::kMarchedFill on a mesh with
  // boundary) does not read the reference, which only clamps it afterwards: with two threads or
  // more in options.execution the two marches run side by side. The same field either way.
  absl::StatusOr<ReferenceAndField> ComputeWithReference(
      std::span<const SurfacePoint> sources, const OpenBoundaryOptions& options = {}) const;
  // The same, the field alone.
  absl::StatusOr<OpenBoundaryField> Compute(std::span<const SurfacePoint> sources,
                                            const OpenBoundaryOptions& options = {}) const;

  // Builds now the crossing tables of every hole that queries with `options` may cross, which
  // Compute otherwise builds on first need (for the holes its shadow reaches). For a server that
  // prefers paying at upload, and for benchmarks that time the correction pass alone.
  // Cancelled when options.execution.cancel fired.
  absl::Status BuildHoleTables(const OpenBoundaryOptions& options = {}) const;

  std::size_t memory_bytes() const;

  const std::deque<HoleModel>& hole_models() const { return holes_; }

  // The mesh with its holes filled (PatchModel::kMarchedFill), built by the first query that
  // needs it (or BuildHoleTables) and kept; concurrent first queries wait for one build, which
  // is cancellable. nullptr until built.
  const FilledDomain* filled_domain() const { return domain_.get(); }
  // The same, built now if it is not yet (Cancelled, when `execution`'s cancel hook fired,
  // leaves it for the next caller to build); its threads run the build.
  absl::StatusOr<const FilledDomain*> BuildDomain(const ExecutionContext& execution) const;

 private:
  // Whether queries with `options` carry distance across `hole`: never, always, or only once
  // its faired fill's calibration has measured at least one disk (known when the table is built;
  // saddles beyond the curvature gate).
  enum class Crossing { kNever, kAlways, kIfCalibrated };
  static Crossing CrossingOf(const HoleModel& hole, const OpenBoundaryOptions& options);
  // Builds the tables of these holes (loop indices) that are not built yet, side by side on
  // options.execution's threads.
  absl::Status BuildTables(const std::vector<std::size_t>& loops,
                           const OpenBoundaryOptions& options) const;

  // Whether queries with `options` carry distance across the filled hole `hole`.
  static bool CrossesFilledHole(const DomainHole& hole, const OpenBoundaryOptions& options);
  // The march across the filled domain from some sources, before it is clamped to the
  // reference.
  struct FilledDomainMarch {
    std::vector<double> distance;       // per vertex of the domain; +inf where not reached
    std::vector<std::uint8_t> crossed;  // per hole of the domain, 1 where the march crossed it
  };
  // Whether queries with `options` march the filled domain: the marched fill on a mesh with
  // boundary.
  bool UsesFilledDomain(const OpenBoundaryOptions& options) const;
  // Compute, with the filled domain's march done already when `march` is given (for the same
  // sources and options); otherwise it marches when it needs to.
  absl::StatusOr<OpenBoundaryField> Correct(std::span<const SurfacePoint> sources,
                                            const DistanceField& reference,
                                            const OpenBoundaryOptions& options,
                                            const FilledDomainMarch* march) const;
  // That march alone, building the domain on first need (options.execution's threads build it).
  // InvalidArgument for bad sources or max_distance, Cancelled when options.execution.cancel
  // fired.
  absl::StatusOr<FilledDomainMarch> MarchFilledDomain(std::span<const SurfacePoint> sources,
                                                      const OpenBoundaryOptions& options) const;
  // The field from the filled domain's march (the domain built): clamped to the reference,
  // and the holes the query's shadow reaches reported.
  void CombineWithReference(const DistanceField& reference, const FilledDomainMarch& march,
                            const OpenBoundaryOptions& options, OpenBoundaryField& result) const;

  const FastMarchingSolver& fmm_;
  const MeshAnalysis& analysis_;
  std::deque<HoleModel> holes_;         // not movable (each builds its tables once, on first need)
  FilledDomainOptions domain_options_;  // its execution context comes from each build's caller
  BuiltOnce<FilledDomain> domain_;
};

}  // namespace geodesic
