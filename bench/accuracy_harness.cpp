// Accuracy harness: how much of the error that holes cause does open-boundary FMM remove?
//
// For every mesh of a folder and every seed: pick a source vertex from the seed, punch holes
// that keep it (core/hole_punching.h), and compare on the holed mesh M'
//   - plain FMM on the closed mesh M (the reference of E_hole),
//   - plain FMM on M',
//   - open-boundary FMM on M' (reusing the plain FMM field of M' as its reference),
//   - with CGAL, the baseline a user assembles: every hole filled by CGAL's
//     triangulate_refine_and_fair_hole, then plain FMM on the filled mesh (bench/cgal_hole_fill.h),
// with E_hole = mean relative error against FMM on M, and (with --exact) E_exact = mean relative
// error against CGAL's exact polyhedral distance on M. Metric definitions: docs/algorithm.md.
//
// With CGAL it also measures the fills as geometry: how far the marched fills and CGAL's lie from
// the surface the punch removed (bench/hidden_surface_oracle.h), and with --oracle-fill what the
// crossing would be worth with the fills moved onto that surface.
//
// Prints one table per mesh as it finishes, then a summary (median and worst ratio, per-mesh
// medians); --csv writes every number at full precision, --baseline compares with an earlier
// CSV (joined on mesh, seed, holes, radius), --markdown writes the tables for docs/benchmarks.md.
// Run with --help for the options.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "bench/bench_common.h"
#include "core/error_metrics.h"
#include "core/fast_marching.h"
#include "core/hole_model.h"
#include "core/hole_punching.h"
#include "core/mesh_io.h"
#include "core/open_boundary_fmm.h"
#include "core/prepared_mesh.h"
#include "core/surface_point.h"
#ifdef GEODESIC_HAVE_EXACT_GEODESICS
#include "bench/exact_geodesics.h"
#endif
#ifdef GEODESIC_HAVE_CGAL_FILL
#include "bench/cgal_hole_fill.h"
#endif
#ifdef GEODESIC_HAVE_HIDDEN_SURFACE_ORACLE
#include "bench/hidden_surface_oracle.h"
#endif

namespace geodesic::bench {
namespace {

constexpr const char* kUsage = R"(usage: accuracy_harness [options]

  --meshes DIR          folder of closed meshes (default $GEODESIC_MESHES, else ../shared/meshes)
  --meshes-list A,B     only these meshes (file names without extension), in this order
  --seeds N             seeds first-seed .. first-seed + N - 1 (default 8)
  --first-seed S        (default 1)
  --holes SPEC          number of holes: K, a list 1,3,5 (each run), or a range 1:5 (one drawn
                        per seed) (default 1:5)
  --radius SPEC         hole radius as a fraction of sqrt(area), same forms (default 0.03:0.12)
  --lambda L            open-boundary priority blend (default 0.5)
  --lambda-sweep SPEC   also measure E_hole(open) for these lambdas, e.g. 0:1:0.1 or 0,0.5,1
  --patch-model NAME    how distance crosses a hole (core/hole_model.h): none, intrinsic-cap,
                        normal-arc, tangent-hinge, conservative, faired-fill, marched-fill
                        (default: the solver's default)
  --max-patch-curvature K  holes with more |total curvature| are not crossed (default: the
                        solver's default)
  --strict-gate         never cross holes beyond --max-patch-curvature, not even the calibrated
                        saddles
  --max-filled-curvature K  marched-fill: filled holes with more |total curvature| are not
                        crossed (default: no gate)
  --max-fill-crease C   marched-fill: filled holes whose fill leaves more curvature than C on
                        its rim are not crossed (default 2 pi; inf: no gate)
  --fill-continuity C   marched-fill: 1 (tangent-continuous fills, the default) or 2
                        (curvature-continuous)
  --fill-weights W      marched-fill: the fills' fairing weights, uniform (default) or
                        cotangent
  --fill-spacing S      marched-fill: the fills' spacing, rim (the rim's arc spacing, default)
                        or surroundings (the surface's edge length at the rim)
  --fill-spacing-scale F  marched-fill: the fills' spacing times F (default 0.75; below 1
                        finer)
  --fill-disk-like-only marched-fill: fill only loops whose rim turns like a disk's boundary
  --calibrated-fills    marched-fill: lengthen the fills by their calibration
                        (fill_calibration.h; off by default)
  --uncalibrated-fills  marched-fill: do not (the default)
  --calibration-quantile Q  marched-fill: the calibration pairs' quantile that becomes a fill's
                        stretch (default 0.25)
  --oracle-fill K       marched-fill, a measurement and not a method: move each fill onto the
                        surface the punch removed (hidden_surface_oracle.h), the move averaged
                        K times over the fill (0: the fill on the true surface; more: only its
                        coarser shape)
  --exact               also E_exact against CGAL exact geodesics on the closed mesh
  --cache-dir DIR       cache of exact fields (default: in the build directory)
  --exact-jobs N        compute missing exact fields on N threads (default 1)
  --csv OUT             write every row at full precision
  --lambda-csv OUT      the lambda sweep as CSV (lambda, one column per mesh, all)
  --baseline CSV        compare with an earlier --csv output
  --markdown OUT        write the summary and tables as Markdown
  --quiet               only the summary

The source of a seed is the same vertex in every program (bench_common.h SourceFromSeed), so
exact fields cached by update_rule_accuracy are reused here and the other way round.
)";

struct Options {
  std::string mesh_dir = kDefaultMeshDir;
  std::vector<std::string> mesh_names;
  int num_seeds = 8;
  std::uint64_t first_seed = 1;
  ValueSpec holes;
  ValueSpec radius;
  double lambda = 0.5;
  std::vector<double> lambda_sweep;
  OpenBoundaryOptions open;  // lambda is set from `lambda`
  FilledDomainOptions domain;
  int oracle_smoothing = -1;  // --oracle-fill K; -1: the fills as the method makes them
  bool exact = false;
  int exact_jobs = 1;
  std::string cache_dir = DefaultExactCacheDir();
  std::string csv_path;
  std::string lambda_csv_path;
  std::string baseline_path;
  std::string markdown_path;
  bool quiet = false;
};

struct Row {
  std::string mesh;
  std::uint64_t seed = 0;
  int holes = 0;
  double radius = 0;
  VertexId source = 0;  // in M
  int attempt = 0;
  std::size_t vertices = 0;        // of M
  std::size_t vertices_holed = 0;  // of M'
  std::size_t boundary_loops = 0;
  std::size_t shadow = 0;
  std::size_t corrected = 0;
  double e_hole_fmm = NAN, e_hole_open = NAN, ratio = NAN;
  // The CGAL fill + plain FMM baseline (NaN without CGAL): E_hole and its ratio to plain FMM.
  double e_hole_fill = NAN, fill_ratio = NAN;
  double fill_ms = 0;  // CGAL's fill of every loop, then plain FMM on the filled mesh
  // marched-fill: the fills' total area over the area the punch removed (M minus M'), and their
  // mean edge length over that of the surface's edges at their rims (NaN for other models).
  double fill_area_ratio = NAN, fill_edge_ratio = NAN;
  // How far the fills lie from the surface the punch removed (FillOffset), the marched fills'
  // and CGAL's (NaN without CGAL).
  double fill_offset = NAN, cgal_fill_offset = NAN;
  double e_hole_open_below = NAN;  // the part of e_hole_open from values below D_fmm(M)
  double e_exact_fmm_holed = NAN, e_exact_open_holed = NAN, e_exact_fmm_closed = NAN;
  double exact_vs_closed = NAN;  // e_exact_open_holed / e_exact_fmm_closed
  // Vertices of M' outside chord <= D_open <= D_fmm(M') (relative tolerance 1e-9), or NaN.
  std::size_t violations = 0;
  double fmm_ms = 0;          // plain FMM on M'
  double tables_ms = 0;       // the crossing tables, built before the open-boundary pass
  double open_ms = 0;         // open-boundary on M' with the reused reference
  std::vector<double> sweep;  // E_hole(open) per lambda of the sweep
  std::string error;          // non-empty when the configuration could not be run
};

constexpr std::pair<const char*, PatchModel> kPatchModels[] = {
    {"none", PatchModel::kNone},
    {"intrinsic-cap", PatchModel::kIntrinsicCap},
    {"normal-arc", PatchModel::kNormalArc},
    {"tangent-hinge", PatchModel::kTangentHinge},
    {"conservative", PatchModel::kConservative},
    {"faired-fill", PatchModel::kFairedFill},
    {"marched-fill", PatchModel::kMarchedFill},
};

absl::StatusOr<PatchModel> ParsePatchModel(const std::string& name) {
  for (const auto& [n, model] : kPatchModels) {
    if (name == n) return model;
  }
  return absl::InvalidArgumentError("--patch-model: unknown model '" + name + "'");
}

std::string PatchModelName(PatchModel model) {
  for (const auto& [n, m] : kPatchModels) {
    if (m == model) return n;
  }
  return "?";
}

// The open-boundary settings in words, for the headers of the outputs.
std::string DescribeOpenOptions(const Options& o) {
  if (o.open.patch_model == PatchModel::kMarchedFill) {
    return absl::StrFormat(
        "lambda %g, patch model marched-fill (continuity %d, %s weights, %s spacing x %g, %s, "
        "%s%s), max filled curvature %g, max fill crease %.3g",
        o.lambda, o.domain.continuity,
        o.domain.fill_shape.weights == FairingWeights::kCotangent ? "cotangent" : "uniform",
        o.domain.fill_shape.spacing == FillSpacing::kSurroundingEdges ? "surroundings" : "rim",
        o.domain.fill_shape.spacing_scale,
        o.domain.fill_every_loop ? "every loop filled" : "disk-like loops filled",
        o.domain.calibrate
            ? absl::StrFormat("calibrated at quantile %g", o.domain.calibration_quantile)
            : "uncalibrated",
        o.oracle_smoothing < 0
            ? ""
            : absl::StrFormat(", ORACLE: fills moved onto the removed surface, the move averaged "
                              "%d times",
                              o.oracle_smoothing),
        o.open.max_filled_curvature, o.open.max_fill_crease);
  }
  return absl::StrFormat(
      "lambda %g, patch model %s, max patch curvature %g%s", o.lambda,
      PatchModelName(o.open.patch_model), o.open.max_patch_curvature,
      o.open.cross_calibrated_saddles ? " (beyond it: calibrated saddles)" : " (strict)");
}

absl::StatusOr<Options> ParseOptions(int argc, char** argv) {
  Options o;
  std::string holes_text = "1:5", radius_text = "0.03:0.12";
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&]() -> absl::StatusOr<std::string> {
      if (i + 1 >= argc) return absl::InvalidArgumentError(arg + " needs a value");
      return std::string(argv[++i]);
    };
    auto number = [&](double& out) -> absl::Status {
      absl::StatusOr<std::string> v = value();
      if (!v.ok()) return v.status();
      if (!absl::SimpleAtod(*v, &out) || !std::isfinite(out)) {
        return absl::InvalidArgumentError(absl::StrFormat("%s: '%s' is not a number", arg, *v));
      }
      return absl::OkStatus();
    };
    // A whole number in [low, high], into an integer option.
    auto integer = [&](double low, double high, auto& out) -> absl::Status {
      double n = 0;
      if (absl::Status read = number(n); !read.ok()) return read;
      if (n < low || n > high || n != std::floor(n)) {
        return absl::InvalidArgumentError(
            absl::StrFormat("%s must be an integer in [%.0f, %.0f]", arg, low, high));
      }
      out = static_cast<std::remove_reference_t<decltype(out)>>(n);
      return absl::OkStatus();
    };
    absl::Status status;
    if (arg == "--help" || arg == "-h") {
      std::cout << kUsage;
      std::exit(0);
    } else if (arg == "--meshes") {
      absl::StatusOr<std::string> v = value();
      if (!v.ok()) return v.status();
      o.mesh_dir = *v;
    } else if (arg == "--meshes-list") {
      absl::StatusOr<std::string> v = value();
      if (!v.ok()) return v.status();
      o.mesh_names = SplitList(*v);
    } else if (arg == "--exact-jobs") {
      status = integer(1, 256, o.exact_jobs);
    } else if (arg == "--seeds") {
      status = integer(1, 1e9, o.num_seeds);
    } else if (arg == "--first-seed") {
      status = integer(0, 1e9, o.first_seed);
    } else if (arg == "--holes" || arg == "--radius" || arg == "--lambda-sweep" ||
               arg == "--cache-dir" || arg == "--csv" || arg == "--lambda-csv" ||
               arg == "--baseline" || arg == "--markdown") {
      absl::StatusOr<std::string> v = value();
      if (!v.ok()) return v.status();
      if (arg == "--holes") holes_text = *v;
      if (arg == "--radius") radius_text = *v;
      if (arg == "--cache-dir") o.cache_dir = *v;
      if (arg == "--csv") o.csv_path = *v;
      if (arg == "--lambda-csv") o.lambda_csv_path = *v;
      if (arg == "--baseline") o.baseline_path = *v;
      if (arg == "--markdown") o.markdown_path = *v;
      if (arg == "--lambda-sweep") {
        // "a:b:step" or a list.
        const std::vector<std::string> parts = SplitList(*v, ':');
        if (parts.size() == 3) {
          double lo, hi, step;
          if (!absl::SimpleAtod(parts[0], &lo) || !absl::SimpleAtod(parts[1], &hi) ||
              !absl::SimpleAtod(parts[2], &step) || !(step > 0) || hi < lo) {
            return absl::InvalidArgumentError("--lambda-sweep: expected LOW:HIGH:STEP");
          }
          for (int k = 0; lo + k * step <= hi + 1e-9; ++k) {
            o.lambda_sweep.push_back(std::round((lo + k * step) * 1e6) / 1e6);
          }
        } else {
          for (const std::string& p : SplitList(*v)) {
            double l;
            if (!absl::SimpleAtod(p, &l)) {
              return absl::InvalidArgumentError("--lambda-sweep: '" + p + "' is not a number");
            }
            o.lambda_sweep.push_back(l);
          }
        }
      }
    } else if (arg == "--lambda") {
      status = number(o.lambda);
    } else if (arg == "--patch-model") {
      absl::StatusOr<std::string> v = value();
      if (!v.ok()) return v.status();
      absl::StatusOr<PatchModel> model = ParsePatchModel(*v);
      if (!model.ok()) return model.status();
      o.open.patch_model = *model;
    } else if (arg == "--max-patch-curvature") {
      status = number(o.open.max_patch_curvature);
    } else if (arg == "--strict-gate") {
      o.open.cross_calibrated_saddles = false;
    } else if (arg == "--max-filled-curvature") {
      status = number(o.open.max_filled_curvature);
    } else if (arg == "--fill-continuity") {
      double c = 0;
      status = number(c);
      if (status.ok() && c != 1 && c != 2) {
        status = absl::InvalidArgumentError("--fill-continuity must be 1 or 2");
      }
      o.domain.continuity = static_cast<int>(c);
    } else if (arg == "--fill-weights") {
      absl::StatusOr<std::string> v = value();
      if (!v.ok()) return v.status();
      if (*v == "uniform") {
        o.domain.fill_shape.weights = FairingWeights::kUniform;
      } else if (*v == "cotangent") {
        o.domain.fill_shape.weights = FairingWeights::kCotangent;
      } else {
        status = absl::InvalidArgumentError("--fill-weights must be uniform or cotangent");
      }
    } else if (arg == "--fill-spacing") {
      absl::StatusOr<std::string> v = value();
      if (!v.ok()) return v.status();
      if (*v == "rim") {
        o.domain.fill_shape.spacing = FillSpacing::kRimArc;
      } else if (*v == "surroundings") {
        o.domain.fill_shape.spacing = FillSpacing::kSurroundingEdges;
      } else {
        status = absl::InvalidArgumentError("--fill-spacing must be rim or surroundings");
      }
    } else if (arg == "--fill-spacing-scale") {
      status = number(o.domain.fill_shape.spacing_scale);
      if (status.ok() && !(o.domain.fill_shape.spacing_scale > 0)) {
        status = absl::InvalidArgumentError("--fill-spacing-scale must be positive");
      }
    } else if (arg == "--fill-disk-like-only") {
      o.domain.fill_every_loop = false;
    } else if (arg == "--calibrated-fills") {
      o.domain.calibrate = true;
    } else if (arg == "--uncalibrated-fills") {
      o.domain.calibrate = false;
    } else if (arg == "--calibration-quantile") {
      status = number(o.domain.calibration_quantile);
    } else if (arg == "--max-fill-crease") {
      status = number(o.open.max_fill_crease);
    } else if (arg == "--oracle-fill") {
      status = integer(0, 1e6, o.oracle_smoothing);
    } else if (arg == "--exact") {
      o.exact = true;
    } else if (arg == "--quiet") {
      o.quiet = true;
    } else {
      status = absl::InvalidArgumentError("unknown argument " + arg);
    }
    if (!status.ok()) return status;
  }
  absl::StatusOr<ValueSpec> holes = ParseValueSpec(holes_text, /*integer=*/true);
  if (!holes.ok())
    return absl::InvalidArgumentError("--holes: " + std::string(holes.status().message()));
  absl::StatusOr<ValueSpec> radius = ParseValueSpec(radius_text, /*integer=*/false);
  if (!radius.ok())
    return absl::InvalidArgumentError("--radius: " + std::string(radius.status().message()));
  o.holes = *holes;
  o.radius = *radius;
#ifndef GEODESIC_HAVE_HIDDEN_SURFACE_ORACLE
  if (o.oracle_smoothing >= 0) {
    return absl::FailedPreconditionError(
        "--oracle-fill needs CGAL: this build has none (scripts/install-deps.sh --bench, then "
        "reconfigure)");
  }
#endif
#ifndef GEODESIC_HAVE_EXACT_GEODESICS
  if (o.exact) {
    return absl::FailedPreconditionError(
        "--exact needs CGAL: this build has none (scripts/install-deps.sh --bench, then "
        "reconfigure)");
  }
#endif
  return o;
}

double Milliseconds(std::chrono::steady_clock::duration d) {
  return std::chrono::duration<double, std::milli>(d).count();
}

std::size_t CountViolations(const TriangleMesh& mesh, VertexId source, std::span<const double> open,
                            std::span<const double> fmm) {
  const Vec3 s = mesh.position(source);
  std::size_t count = 0;
  for (VertexId v = 0; v < mesh.num_vertices(); ++v) {
    const double d = open[v];
    if (std::isnan(d)) {
      ++count;
      continue;
    }
    if (std::isinf(fmm[v])) {
      count += std::isinf(d) ? 0 : 1;
      continue;
    }
    const double chord = Distance(mesh.position(v), s);
    const double tolerance = 1e-9 * std::max(1.0, fmm[v]);
    if (d < chord - tolerance || d > fmm[v] + tolerance) ++count;
  }
  return count;
}

double TriangleArea(const TriangleMesh& mesh, const Triangle& t) {
  return 0.5 * Norm(Cross(mesh.position(t[1]) - mesh.position(t[0]),
                          mesh.position(t[2]) - mesh.position(t[0])));
}

double SurfaceArea(const TriangleMesh& mesh) {
  double area = 0;
  for (const Triangle& t : mesh.triangles()) area += TriangleArea(mesh, t);
  return area;
}

// The area of triangle `t` of `surface` (a mesh, or the mesh with its fills).
template <typename Surface>
double TriangleArea(const Surface& surface, const Triangle& t) {
  const Vec3& a = surface.position(t[0]);
  return 0.5 * Norm(Cross(surface.position(t[1]) - a, surface.position(t[2]) - a));
}

// The fills' area over the area the punch removed from `closed`, and the fills' mean edge length
// over the mean length of the mesh's edges at the rims (a diagnostic of the fills' shape and
// density).
std::pair<double, double> FillShape(const TriangleMesh& closed, const FilledDomain& domain) {
  const ExtendedMesh& filled = domain.mesh();
  auto area = [&](const Triangle& t) { return TriangleArea(filled, t); };
  const std::size_t nv = domain.original_vertices();
  auto edge = [&](const Triangle& t, int k) {
    return Distance(filled.position(t[k]), filled.position(t[(k + 1) % 3]));
  };
  // A mesh vertex on a fill's face is a rim vertex.
  std::vector<std::uint8_t> rim(nv, 0);
  double fill_area = 0, fill_edges = 0;
  std::size_t fill_count = 0;
  for (FaceId f = static_cast<FaceId>(domain.original_faces()); f < filled.num_faces(); ++f) {
    const Triangle& t = filled.triangle(f);
    fill_area += area(t);
    for (int k = 0; k < 3; ++k) {
      fill_edges += edge(t, k), ++fill_count;
      if (t[k] < nv) rim[t[k]] = 1;
    }
  }
  double holed_area = 0, rim_edges = 0;
  std::size_t rim_count = 0;
  for (FaceId f = 0; f < domain.original_faces(); ++f) {
    const Triangle& t = filled.triangle(f);
    holed_area += area(t);
    for (int k = 0; k < 3; ++k) {
      if (rim[t[k]] || rim[t[(k + 1) % 3]]) rim_edges += edge(t, k), ++rim_count;
    }
  }
  const double removed = SurfaceArea(closed) - holed_area;
  return {removed > 0 ? fill_area / removed : NAN,
          fill_count > 0 && rim_count > 0 ? (fill_edges / static_cast<double>(fill_count)) /
                                                (rim_edges / static_cast<double>(rim_count))
                                          : NAN};
}

// The mean length of the rims' edges (the holes' boundary edges): the unit FillOffset counts in.
double MeanRimEdge(const MeshAnalysis& analysis) {
  double perimeter = 0;
  std::size_t edges = 0;
  for (const BoundaryLoop& loop : analysis.boundary_loops) {
    perimeter += loop.perimeter;
    edges += loop.vertices.size();
  }
  return edges > 0 ? perimeter / static_cast<double>(edges) : NAN;
}

#ifdef GEODESIC_HAVE_HIDDEN_SURFACE_ORACLE
// How far a fill lies from the surface it stands in for: the distance of its faces' centroids
// from the surface the punch removed, weighted by the faces' areas, in `unit`s. The fill is the
// faces [first_face, end) of `surface` (the marched fills or CGAL's, after the mesh's own).
template <typename Surface>
double FillOffset(const HiddenSurfaceOracle& oracle, const Surface& surface, std::size_t first_face,
                  double unit) {
  double weighted = 0, area = 0;
  for (std::size_t f = first_face; f < surface.num_faces(); ++f) {
    const Triangle& t = surface.triangle(static_cast<FaceId>(f));
    const Vec3 centroid =
        (1.0 / 3) * (surface.position(t[0]) + surface.position(t[1]) + surface.position(t[2]));
    const double face_area = TriangleArea(surface, t);
    weighted += face_area * oracle.DistanceTo(centroid);
    area += face_area;
  }
  return area > 0 ? weighted / area / unit : NAN;
}
#endif

// Everything computed once per (mesh, source).
struct SourceData {
  DistanceField closed_fmm;
  std::vector<double> exact;  // empty without --exact
  double e_exact_fmm_closed = NAN;
};

class Harness {
 public:
  explicit Harness(Options options) : o_(std::move(options)) {}

  int Run() {
    absl::StatusOr<std::vector<MeshFile>> meshes = ListMeshFiles(o_.mesh_dir, o_.mesh_names);
    if (!meshes.ok()) {
      std::cerr << "accuracy_harness: " << meshes.status().message() << "\n";
      return 1;
    }
    if (meshes->empty()) {
      std::cerr << "accuracy_harness: no meshes in " << o_.mesh_dir << "\n";
      return 1;
    }
    if (!o_.baseline_path.empty()) {
      if (absl::Status s = LoadBaseline(); !s.ok()) {
        std::cerr << "accuracy_harness: --baseline: " << s.message() << "\n";
        return 1;
      }
    }
    if (!o_.quiet) {
      std::cout << absl::StrFormat(
          "accuracy_harness: %d meshes x %d seeds (from %d), holes %s, radius %s x sqrt(area), "
          "%s%s\n\n",
          meshes->size(), o_.num_seeds, o_.first_seed, o_.holes.ToString(), o_.radius.ToString(),
          DescribeOpenOptions(o_), o_.exact ? ", with E_exact" : "");
    }
    for (const MeshFile& mesh : *meshes) RunMesh(mesh);
    return Report();
  }

 private:
  void RunMesh(const MeshFile& file) {
    const std::size_t first_row = rows_.size();
    std::cerr << "accuracy_harness: " << file.name << " ..." << std::endl;
    absl::StatusOr<TriangleMesh> loaded = LoadMesh(file.path);
    if (!loaded.ok()) {
      Row row;
      row.mesh = file.name;
      row.error = std::string(loaded.status().message());
      rows_.push_back(row);
      PrintMeshTable(first_row);
      return;
    }
    const TriangleMesh& mesh = *loaded;
    const FastMarchingSolver closed_solver(mesh);
#ifdef GEODESIC_HAVE_EXACT_GEODESICS
    std::unique_ptr<ExactGeodesics> exact;
    if (o_.exact) {
      exact = std::make_unique<ExactGeodesics>(mesh, o_.cache_dir);
      // The first-choice sources of all seeds in parallel; later choices (when holes cannot
      // avoid the first) are computed when needed.
      if (o_.exact_jobs > 1 && !o_.cache_dir.empty()) {
        std::vector<VertexId> sources;
        for (int k = 0; k < o_.num_seeds; ++k) {
          sources.push_back(SourceFromSeed(mesh, o_.first_seed + static_cast<std::uint64_t>(k)));
        }
        if (absl::Status s = PrefillExactCache(mesh, o_.cache_dir, sources, o_.exact_jobs);
            !s.ok()) {
          std::cerr << "accuracy_harness: " << s.message() << "\n";
        }
      }
    }
#endif
    std::map<VertexId, SourceData> per_source;
    auto source_data = [&](VertexId source) -> absl::StatusOr<const SourceData*> {
      auto it = per_source.find(source);
      if (it != per_source.end()) return &it->second;
      SourceData data;
      const SurfacePoint s = SurfacePoint::AtVertex(source);
      absl::StatusOr<DistanceField> closed = closed_solver.Compute({&s, 1});
      if (!closed.ok()) return closed.status();
      data.closed_fmm = *std::move(closed);
#ifdef GEODESIC_HAVE_EXACT_GEODESICS
      if (exact != nullptr) {
        absl::StatusOr<ExactField> field = exact->FromVertex(source);
        if (!field.ok()) return field.status();
        if (!field->from_cache) {
          std::cerr << absl::StrFormat("  exact distances from vertex %u: %.1f s\n", source,
                                       field->compute_seconds);
        }
        data.exact = std::move(field->distance);
        data.e_exact_fmm_closed = MeanRelativeError(data.closed_fmm.distance, data.exact).mean;
      }
#endif
      return &per_source.emplace(source, std::move(data)).first->second;
    };

    for (int k = 0; k < o_.num_seeds; ++k) {
      const std::uint64_t seed = o_.first_seed + static_cast<std::uint64_t>(k);
      for (double holes : o_.holes.ForSeed(seed, kHolesCountSalt)) {
        for (double radius : o_.radius.ForSeed(seed, kHoleRadiusSalt)) {
          Row row;
          row.mesh = file.name;
          row.seed = seed;
          row.holes = static_cast<int>(holes);
          row.radius = radius;
          row.vertices = mesh.num_vertices();
          RunConfiguration(mesh, source_data, row);
          rows_.push_back(std::move(row));
        }
      }
    }
    PrintMeshTable(first_row);
  }

  template <typename SourceDataFn>
  void RunConfiguration(const TriangleMesh& mesh, SourceDataFn& source_data, Row& row) {
    absl::StatusOr<HoledConfiguration> holed_config =
        PunchHolesForSeed(mesh, row.seed, row.holes, row.radius);
    if (!holed_config.ok()) {
      row.error = std::string(holed_config.status().message());
      return;
    }
    row.source = holed_config->source;
    row.attempt = holed_config->attempt;
    PunchedMesh* punched = &holed_config->punched;
    absl::StatusOr<const SourceData*> data = source_data(row.source);
    if (!data.ok()) {
      row.error = std::string(data.status().message());
      return;
    }
    const std::vector<VertexId> original_vertex = std::move(punched->original_vertex);
    const VertexId source = *punched->kept_vertex;
    FilledDomainOptions domain_options = o_.domain;
#ifdef GEODESIC_HAVE_HIDDEN_SURFACE_ORACLE
    const auto oracle =
        std::make_shared<const HiddenSurfaceOracle>(mesh, punched->mesh, original_vertex);
    if (o_.oracle_smoothing >= 0) {
      domain_options.reshape_fill = [oracle, smoothing = o_.oracle_smoothing](
                                        const BoundaryLoop& rim, HoleFill& fill) {
        oracle->Reshape(rim, smoothing, fill);
      };
    }
#endif
    const std::shared_ptr<const PreparedMesh> holed =
        PreparedMesh::Create(std::move(punched->mesh), domain_options);
    row.vertices_holed = holed->mesh().num_vertices();
    row.boundary_loops = holed->analysis().boundary_loops.size();
    [[maybe_unused]] const double rim_edge = MeanRimEdge(holed->analysis());

    OpenBoundaryOptions open_options = o_.open;
    open_options.lambda = o_.lambda;
    // Built once per mesh (a first query would build them), so timed apart from the pass, and
    // first, so that the two timed runs below find the caches in the same state.
    auto start = std::chrono::steady_clock::now();
    if (absl::Status tables = holed->open_boundary().BuildHoleTables(open_options); !tables.ok()) {
      row.error = "crossing tables: " + std::string(tables.message());
      return;
    }
    row.tables_ms = Milliseconds(std::chrono::steady_clock::now() - start);
    if (const FilledDomain* domain = holed->open_boundary().filled_domain();
        domain != nullptr && open_options.patch_model == PatchModel::kMarchedFill) {
      std::tie(row.fill_area_ratio, row.fill_edge_ratio) = FillShape(mesh, *domain);
#ifdef GEODESIC_HAVE_HIDDEN_SURFACE_ORACLE
      row.fill_offset = FillOffset(*oracle, domain->mesh(), domain->original_faces(), rim_edge);
#endif
    }

    const SurfacePoint s = SurfacePoint::AtVertex(source);
    start = std::chrono::steady_clock::now();
    absl::StatusOr<DistanceField> fmm = holed->fast_marching().Compute({&s, 1});
    row.fmm_ms = Milliseconds(std::chrono::steady_clock::now() - start);
    if (!fmm.ok()) {
      row.error = "fmm on the holed mesh: " + std::string(fmm.status().message());
      return;
    }
    start = std::chrono::steady_clock::now();
    absl::StatusOr<OpenBoundaryField> open =
        holed->open_boundary().Compute({&s, 1}, *fmm, open_options);
    row.open_ms = Milliseconds(std::chrono::steady_clock::now() - start);
    if (!open.ok()) {
      row.error = "open-boundary: " + std::string(open.status().message());
      return;
    }
    row.shadow = open->shadow_count;
    row.corrected = open->corrected_count;
    row.violations = CountViolations(holed->mesh(), source, open->distance, fmm->distance);

    const std::vector<double>& closed = (*data)->closed_fmm.distance;
    row.e_hole_fmm = MeanRelativeError(fmm->distance, closed, original_vertex).mean;
    const RelativeError open_error = MeanRelativeError(open->distance, closed, original_vertex);
    row.e_hole_open = open_error.mean;
    row.e_hole_open_below = open_error.mean_below;
    row.ratio = row.e_hole_fmm > 0 ? row.e_hole_open / row.e_hole_fmm : NAN;
    if (!(*data)->exact.empty()) {
      const std::vector<double>& exact = (*data)->exact;
      row.e_exact_fmm_holed = MeanRelativeError(fmm->distance, exact, original_vertex).mean;
      row.e_exact_open_holed = MeanRelativeError(open->distance, exact, original_vertex).mean;
      row.e_exact_fmm_closed = (*data)->e_exact_fmm_closed;
      row.exact_vs_closed = row.e_exact_open_holed / row.e_exact_fmm_closed;
    }
#ifdef GEODESIC_HAVE_CGAL_FILL
    start = std::chrono::steady_clock::now();
    const absl::StatusOr<CgalFilledMesh> cgal_filled = FillHolesWithCgal(holed->mesh());
    const absl::StatusOr<std::vector<double>> on_fill =
        cgal_filled.ok() ? MarchOnCgalFill(*cgal_filled, {&s, 1})
                         : absl::StatusOr<std::vector<double>>(cgal_filled.status());
    if (on_fill.ok()) {
      row.fill_ms = Milliseconds(std::chrono::steady_clock::now() - start);
#ifdef GEODESIC_HAVE_HIDDEN_SURFACE_ORACLE
      row.cgal_fill_offset =
          FillOffset(*oracle, cgal_filled->mesh, holed->mesh().num_faces(), rim_edge);
#endif
      row.e_hole_fill = MeanRelativeError(*on_fill, closed, original_vertex).mean;
      row.fill_ratio = row.e_hole_fmm > 0 ? row.e_hole_fill / row.e_hole_fmm : NAN;
    }
#endif
    for (double lambda : o_.lambda_sweep) {
      OpenBoundaryOptions sweep_options = open_options;
      sweep_options.lambda = lambda;
      absl::StatusOr<OpenBoundaryField> field =
          holed->open_boundary().Compute({&s, 1}, *fmm, sweep_options);
      row.sweep.push_back(
          field.ok() ? MeanRelativeError(field->distance, closed, original_vertex).mean : NAN);
    }
  }

  static std::string Key(const std::string& mesh, const std::string& seed, int holes,
                         double radius) {
    return absl::StrFormat("%s/%s/%d/%.4f", mesh, seed, holes, radius);
  }

  absl::Status LoadBaseline() {
    absl::StatusOr<std::vector<std::vector<std::string>>> csv = ReadCsv(o_.baseline_path);
    if (!csv.ok()) return csv.status();
    const std::vector<std::string>& header = csv->front();
    auto column = [&](const std::string& name) -> int {
      auto it = std::find(header.begin(), header.end(), name);
      return it == header.end() ? -1 : static_cast<int>(it - header.begin());
    };
    const int mesh = column("mesh"), seed = column("seed"), holes = column("holes"),
              radius = column("radius"), ratio = column("ratio");
    if (mesh < 0 || seed < 0 || holes < 0 || radius < 0 || ratio < 0) {
      return absl::InvalidArgumentError("expected columns mesh, seed, holes, radius, ratio");
    }
    for (std::size_t r = 1; r < csv->size(); ++r) {
      const std::vector<std::string>& f = (*csv)[r];
      if (f.size() != header.size()) continue;
      int h = 0;
      double rad = 0, value = NAN;
      if (!absl::SimpleAtoi(f[holes], &h) || !absl::SimpleAtod(f[radius], &rad)) continue;
      if (!absl::SimpleAtod(f[ratio], &value)) value = NAN;
      baseline_[Key(f[mesh], f[seed], h, rad)] = value;
    }
    return absl::OkStatus();
  }

  double BaselineRatio(const Row& row) const {
    auto it = baseline_.find(Key(row.mesh, absl::StrFormat("%d", row.seed), row.holes, row.radius));
    return it == baseline_.end() ? NAN : it->second;
  }

  Table MakeRowTable(std::size_t begin, std::size_t end) const {
    std::vector<std::string> header = {"mesh", "seed",  "src",    "holes",        "r",
                                       "V'",   "loops", "shadow", "E_hole fmm %", "E_hole open %",
                                       "ratio"};
    if (!baseline_.empty()) header.insert(header.end(), {"base ratio", "change"});
    if (HaveFill()) header.insert(header.end(), {"E_hole fill %", "fill ratio"});
    if (o_.exact) {
      header.insert(header.end(), {"E_exact fmm(M') %", "E_exact open(M') %", "E_exact fmm(M) %",
                                   "open(M')/fmm(M)"});
    }
    header.insert(header.end(), {"viol", "fmm ms", "tables ms", "open ms"});
    Table table(header);
    for (std::size_t i = begin; i < end; ++i) {
      const Row& r = rows_[i];
      if (!r.error.empty()) {
        table.AddRow({r.mesh, absl::StrFormat("%d", r.seed), "-", absl::StrFormat("%d", r.holes),
                      Fixed(r.radius, 4), "error: " + r.error});
        continue;
      }
      std::vector<std::string> cells = {r.mesh,
                                        absl::StrFormat("%d", r.seed),
                                        absl::StrFormat("%u", r.source),
                                        absl::StrFormat("%d", r.holes),
                                        Fixed(r.radius, 4),
                                        absl::StrFormat("%u", r.vertices_holed),
                                        absl::StrFormat("%u", r.boundary_loops),
                                        absl::StrFormat("%u", r.shadow),
                                        PercentSignificant(r.e_hole_fmm),
                                        PercentSignificant(r.e_hole_open),
                                        Fixed(r.ratio, 3)};
      if (!baseline_.empty()) {
        const double base = BaselineRatio(r);
        cells.push_back(Fixed(base, 3));
        cells.push_back(std::isnan(base) ? "-" : absl::StrFormat("%+.3f", r.ratio - base));
      }
      if (HaveFill()) {
        cells.push_back(PercentSignificant(r.e_hole_fill));
        cells.push_back(Fixed(r.fill_ratio, 3));
      }
      if (o_.exact) {
        cells.insert(cells.end(), {Percent(r.e_exact_fmm_holed), Percent(r.e_exact_open_holed),
                                   Percent(r.e_exact_fmm_closed), Fixed(r.exact_vs_closed, 3)});
      }
      cells.insert(cells.end(), {absl::StrFormat("%u", r.violations), Fixed(r.fmm_ms, 1),
                                 Fixed(r.tables_ms, 1), Fixed(r.open_ms, 1)});
      table.AddRow(std::move(cells));
    }
    return table;
  }

  // Whether the CGAL fill baseline was measured (the build has CGAL).
  static constexpr bool HaveFill() {
#ifdef GEODESIC_HAVE_CGAL_FILL
    return true;
#else
    return false;
#endif
  }

  void PrintMeshTable(std::size_t first_row) const {
    if (o_.quiet) return;
    MakeRowTable(first_row, rows_.size()).PrintText(std::cout);
    std::cout << std::endl;
  }

  struct Summary {
    std::vector<std::string> lines;
    Table per_mesh{{}};
  };

  Summary Summarize() const {
    Summary summary;
    std::vector<double> ratios, exact_ratios, base_ratios;
    std::size_t failed = 0, worse = 0, violations = 0, better_than_base = 0, worse_than_base = 0;
    const Row* worst = nullptr;
    const Row* worst_exact = nullptr;
    const Row* worst_excess = nullptr;  // largest E_hole(open) - E_hole(fmm)
    for (const Row& r : rows_) {
      if (!r.error.empty()) {
        ++failed;
        continue;
      }
      violations += r.violations;
      ratios.push_back(r.ratio);
      if (r.ratio > 1) ++worse;
      if (worst_excess == nullptr ||
          r.e_hole_open - r.e_hole_fmm > worst_excess->e_hole_open - worst_excess->e_hole_fmm) {
        worst_excess = &r;
      }
      if (!std::isnan(r.ratio) && (worst == nullptr || r.ratio > worst->ratio)) worst = &r;
      if (o_.exact) {
        exact_ratios.push_back(r.exact_vs_closed);
        if (!std::isnan(r.exact_vs_closed) &&
            (worst_exact == nullptr || r.exact_vs_closed > worst_exact->exact_vs_closed)) {
          worst_exact = &r;
        }
      }
      const double base = BaselineRatio(r);
      if (!std::isnan(base)) {
        base_ratios.push_back(base);
        if (r.ratio < base - 1e-3) ++better_than_base;
        if (r.ratio > base + 1e-3) ++worse_than_base;
      }
    }
    auto describe = [](const Row* r) {
      return r == nullptr ? std::string("-")
                          : absl::StrFormat("%s seed %d, %d holes, r = %.4f", r->mesh, r->seed,
                                            r->holes, r->radius);
    };
    const double median = Median(ratios);
    const double worst_ratio = worst == nullptr ? NAN : worst->ratio;
    summary.lines.push_back(absl::StrFormat(
        "%d configurations (%d could not be run); E_hole ratio open / fmm: median %s, worst %s "
        "(%s); open worse than fmm in %d",
        ratios.size(), failed, Fixed(median, 3), Fixed(worst_ratio, 3), describe(worst), worse));
    summary.lines.push_back(absl::StrFormat(
        "targets: median <= 0.2: %s; worst <= 1.0: %s; bound violations (chord <= D <= D_fmm, "
        "NaN): %d",
        median <= 0.2 ? "met" : "NOT met", worst_ratio <= 1.0 ? "met" : "NOT met", violations));
    if (worst_excess != nullptr) {
      summary.lines.push_back(absl::StrFormat(
          "largest E_hole(open) - E_hole(fmm): %s %% (%s; E_hole fmm %s %%, open %s %%)",
          PercentSignificant(worst_excess->e_hole_open - worst_excess->e_hole_fmm),
          describe(worst_excess), PercentSignificant(worst_excess->e_hole_fmm),
          PercentSignificant(worst_excess->e_hole_open)));
    }
    summary.lines.push_back(absl::StrFormat(
        "mean E_hole: fmm %s %%, open %s %% (%s %% of it below D_fmm(M): the crossing too short)",
        PercentSignificant(MeanOf(&Row::e_hole_fmm)), PercentSignificant(MeanOf(&Row::e_hole_open)),
        Fixed(100 * MeanOf(&Row::e_hole_open_below) / MeanOf(&Row::e_hole_open), 0)));
    if (HaveFill()) summary.lines.push_back(FillComparison());
    std::vector<double> area_ratios, edge_ratios;
    for (const Row& r : rows_) {
      if (!r.error.empty() || std::isnan(r.fill_area_ratio)) continue;
      area_ratios.push_back(r.fill_area_ratio);
      edge_ratios.push_back(r.fill_edge_ratio);
    }
    if (!area_ratios.empty()) {
      summary.lines.push_back(absl::StrFormat(
          "fills: area / area removed median %s (%s-%s); edge length / the rims' surface edges "
          "median %s",
          Fixed(Median(area_ratios), 3),
          Fixed(*std::min_element(area_ratios.begin(), area_ratios.end()), 3),
          Fixed(*std::max_element(area_ratios.begin(), area_ratios.end()), 3),
          Fixed(Median(edge_ratios), 3)));
    }
    std::vector<double> offsets, cgal_offsets;
    int nearer = 0;
    for (const Row& r : rows_) {
      if (!r.error.empty() || !std::isfinite(r.fill_offset) || !std::isfinite(r.cgal_fill_offset)) {
        continue;
      }
      offsets.push_back(r.fill_offset);
      cgal_offsets.push_back(r.cgal_fill_offset);
      nearer += r.fill_offset < r.cgal_fill_offset;
    }
    if (!offsets.empty()) {
      summary.lines.push_back(absl::StrFormat(
          "fills' distance from the surface the punch removed (area-weighted, in the rims' edge "
          "lengths): marched fills median %s, CGAL's %s; the marched fills nearer in %d of %d",
          Fixed(Median(offsets), 3), Fixed(Median(cgal_offsets), 3), nearer, offsets.size()));
    }
    if (o_.exact) {
      const double worst_e = worst_exact == nullptr ? NAN : worst_exact->exact_vs_closed;
      summary.lines.push_back(absl::StrFormat(
          "E_exact(open on M') / E_exact(fmm on M): median %s, worst %s (%s); target <= 1.2: %s",
          Fixed(Median(exact_ratios), 3), Fixed(worst_e, 3), describe(worst_exact),
          worst_e <= 1.2 ? "met" : "NOT met"));
    }
    if (!baseline_.empty()) {
      summary.lines.push_back(absl::StrFormat(
          "vs baseline %s: %d matched, %d better, %d worse (by > 0.001); median ratio %s -> %s",
          o_.baseline_path, base_ratios.size(), better_than_base, worse_than_base,
          Fixed(Median(base_ratios), 3), Fixed(median, 3)));
    }

    std::vector<std::string> header = {
        "mesh",         "V",          "configs", "median E_hole fmm %", "median E_hole open %",
        "median ratio", "worst ratio"};
    if (HaveFill()) header.insert(header.end(), {"median fill ratio", "open better than fill"});
    if (o_.exact) {
      header.insert(header.end(), {"median E_exact fmm(M) %", "median E_exact fmm(M') %",
                                   "median E_exact open(M') %", "median open(M')/fmm(M)"});
    }
    Table per_mesh(header);
    std::vector<std::string> names;
    for (const Row& r : rows_) {
      if (std::find(names.begin(), names.end(), r.mesh) == names.end()) names.push_back(r.mesh);
    }
    for (const std::string& name : names) {
      std::vector<double> fmm, open, ratio, ex_closed, ex_fmm, ex_open, ex_ratio, fill_ratio;
      std::size_t vertices = 0, configs = 0, open_better = 0;
      double worst_mesh = NAN;
      for (const Row& r : rows_) {
        if (r.mesh != name || !r.error.empty()) continue;
        ++configs;
        vertices = r.vertices;
        fmm.push_back(r.e_hole_fmm);
        open.push_back(r.e_hole_open);
        ratio.push_back(r.ratio);
        fill_ratio.push_back(r.fill_ratio);
        if (r.e_hole_open < r.e_hole_fill) ++open_better;
        if (!std::isnan(r.ratio) && (std::isnan(worst_mesh) || r.ratio > worst_mesh)) {
          worst_mesh = r.ratio;
        }
        ex_closed.push_back(r.e_exact_fmm_closed);
        ex_fmm.push_back(r.e_exact_fmm_holed);
        ex_open.push_back(r.e_exact_open_holed);
        ex_ratio.push_back(r.exact_vs_closed);
      }
      std::vector<std::string> cells = {name,
                                        absl::StrFormat("%u", vertices),
                                        absl::StrFormat("%u", configs),
                                        PercentSignificant(Median(fmm)),
                                        PercentSignificant(Median(open)),
                                        Fixed(Median(ratio), 3),
                                        Fixed(worst_mesh, 3)};
      if (HaveFill()) {
        cells.push_back(Fixed(Median(fill_ratio), 3));
        cells.push_back(absl::StrFormat("%u of %u", open_better, configs));
      }
      if (o_.exact) {
        cells.insert(cells.end(), {Percent(Median(ex_closed)), Percent(Median(ex_fmm)),
                                   Percent(Median(ex_open)), Fixed(Median(ex_ratio), 3)});
      }
      per_mesh.AddRow(std::move(cells));
    }
    summary.per_mesh = std::move(per_mesh);
    return summary;
  }

  // Mean of a per-row number over the configurations that ran (NaN rows skipped).
  double MeanOf(double Row::*field) const {
    double sum = 0;
    std::size_t count = 0;
    for (const Row& r : rows_) {
      if (!r.error.empty() || std::isnan(r.*field)) continue;
      sum += r.*field;
      ++count;
    }
    return count > 0 ? sum / static_cast<double>(count) : NAN;
  }

  // The open-boundary method against the CGAL fill + FMM baseline, on the configurations where
  // both ran: the baseline's own median, worst and mean, and the comparison targets (median
  // ratio <= 0.7 x the baseline's, mean E_hole below it, better in >= 75 % of configurations).
  std::string FillComparison() const {
    std::vector<double> open_ratios, fill_ratios;
    std::size_t both = 0, open_better = 0;
    double fill_worst = NAN;
    for (const Row& r : rows_) {
      if (!r.error.empty() || std::isnan(r.fill_ratio) || std::isnan(r.ratio)) continue;
      ++both;
      open_ratios.push_back(r.ratio);
      fill_ratios.push_back(r.fill_ratio);
      if (std::isnan(fill_worst) || r.fill_ratio > fill_worst) fill_worst = r.fill_ratio;
      if (r.e_hole_open < r.e_hole_fill) ++open_better;
    }
    const double open_median = Median(open_ratios), fill_median = Median(fill_ratios);
    const double open_mean = MeanOf(&Row::e_hole_open), fill_mean = MeanOf(&Row::e_hole_fill);
    return absl::StrFormat(
        "CGAL fill + FMM (%d configurations): median ratio %s, worst %s, mean E_hole %s %%; "
        "open against it: median %s = %s x the fill's (target <= 0.7), mean E_hole %s %% "
        "(%s), better in %d of %d = %.0f %% (target >= 75 %%)",
        both, Fixed(fill_median, 3), Fixed(fill_worst, 3), PercentSignificant(fill_mean),
        Fixed(open_median, 3), Fixed(open_median / fill_median, 2), PercentSignificant(open_mean),
        open_mean < fill_mean ? "below the fill's" : "NOT below the fill's", open_better, both,
        both > 0 ? 100.0 * static_cast<double>(open_better) / static_cast<double>(both) : 0.0);
  }

  // Mean E_hole(open) per mesh and over all configurations, and the median ratio to E_hole(fmm),
  // for each lambda of the sweep; NAN where no configuration ran.
  struct LambdaStats {
    std::vector<std::string> meshes;
    std::vector<std::vector<double>> mesh_mean;  // [lambda][mesh]
    std::vector<double> all_mean, median_ratio;  // [lambda]
  };
  LambdaStats SweepStats() const {
    LambdaStats stats;
    for (const Row& r : rows_) {
      if (std::find(stats.meshes.begin(), stats.meshes.end(), r.mesh) == stats.meshes.end()) {
        stats.meshes.push_back(r.mesh);
      }
    }
    for (std::size_t l = 0; l < o_.lambda_sweep.size(); ++l) {
      double total = 0;
      std::size_t count = 0;
      std::vector<double> ratios, means;
      for (const std::string& n : stats.meshes) {
        double sum = 0;
        std::size_t k = 0;
        for (const Row& r : rows_) {
          if (r.mesh != n || !r.error.empty() || l >= r.sweep.size()) continue;
          sum += r.sweep[l];
          ++k;
          ratios.push_back(r.e_hole_fmm > 0 ? r.sweep[l] / r.e_hole_fmm : NAN);
        }
        means.push_back(k > 0 ? sum / static_cast<double>(k) : NAN);
        total += sum;
        count += k;
      }
      stats.mesh_mean.push_back(std::move(means));
      stats.all_mean.push_back(count > 0 ? total / static_cast<double>(count) : NAN);
      stats.median_ratio.push_back(Median(ratios));
    }
    return stats;
  }

  Table LambdaTable() const {
    const LambdaStats stats = SweepStats();
    std::vector<std::string> header = {"lambda"};
    for (const std::string& n : stats.meshes) header.push_back(n + " E_hole %");
    header.push_back("all: mean E_hole %");
    header.push_back("all: median ratio");
    Table table(header);
    auto percent = [](double mean) { return std::isnan(mean) ? "-" : PercentSignificant(mean); };
    for (std::size_t l = 0; l < o_.lambda_sweep.size(); ++l) {
      std::vector<std::string> cells = {absl::StrFormat("%.2f", o_.lambda_sweep[l])};
      for (double mean : stats.mesh_mean[l]) cells.push_back(percent(mean));
      cells.push_back(percent(stats.all_mean[l]));
      cells.push_back(Fixed(stats.median_ratio[l], 3));
      table.AddRow(std::move(cells));
    }
    return table;
  }

  bool WriteCsv() const {
    std::ofstream out(o_.csv_path);
    out << "mesh,seed,source,source_attempt,holes,radius,vertices,vertices_holed,boundary_loops,"
           "shadow,corrected,e_hole_fmm,e_hole_open,ratio,e_exact_fmm_holed,e_exact_open_holed,"
           "e_exact_fmm_closed,exact_open_holed_over_fmm_closed,violations,fmm_ms,tables_ms,open_"
           "ms,e_hole_fill,fill_ratio,fill_ms,fill_area_ratio,fill_edge_ratio,e_hole_open_below,"
           "fill_offset,cgal_fill_offset,error\n";
    for (const Row& r : rows_) {
      std::string error = r.error;
      std::replace(error.begin(), error.end(), ',', ';');
      out << absl::StrFormat(
          "%s,%d,%u,%d,%d,%.4f,%u,%u,%u,%u,%u,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%u,%.3f,%.3f,%.3f,"
          "%.9g,%.9g,%.3f,%.6g,%.6g,%.9g,%.6g,%.6g,%s\n",
          r.mesh, r.seed, r.source, r.attempt, r.holes, r.radius, r.vertices, r.vertices_holed,
          r.boundary_loops, r.shadow, r.corrected, r.e_hole_fmm, r.e_hole_open, r.ratio,
          r.e_exact_fmm_holed, r.e_exact_open_holed, r.e_exact_fmm_closed, r.exact_vs_closed,
          r.violations, r.fmm_ms, r.tables_ms, r.open_ms, r.e_hole_fill, r.fill_ratio, r.fill_ms,
          r.fill_area_ratio, r.fill_edge_ratio, r.e_hole_open_below, r.fill_offset,
          r.cgal_fill_offset, error);
    }
    return static_cast<bool>(out);
  }

  bool WriteLambdaCsv() const {
    const LambdaStats stats = SweepStats();
    std::ofstream out(o_.lambda_csv_path);
    out << "lambda," << absl::StrJoin(stats.meshes, ",") << ",all\n";
    for (std::size_t l = 0; l < o_.lambda_sweep.size(); ++l) {
      out << absl::StrFormat("%.4f", o_.lambda_sweep[l]);
      for (double mean : stats.mesh_mean[l]) out << absl::StrFormat(",%.9g", 100 * mean);
      out << absl::StrFormat(",%.9g\n", 100 * stats.all_mean[l]);
    }
    return static_cast<bool>(out);
  }

  int Report() const {
    const Summary summary = Summarize();
    std::cout << "Summary\n";
    for (const std::string& line : summary.lines) std::cout << "  " << line << "\n";
    std::cout << "\n";
    summary.per_mesh.PrintText(std::cout);
    if (!o_.lambda_sweep.empty()) {
      std::cout << "\nE_hole(open) mean over configurations, per lambda\n";
      LambdaTable().PrintText(std::cout);
    }
    int status = 0;
    if (!o_.csv_path.empty() && !WriteCsv()) {
      std::cerr << "accuracy_harness: cannot write " << o_.csv_path << "\n";
      status = 1;
    }
    if (!o_.lambda_csv_path.empty() && !WriteLambdaCsv()) {
      std::cerr << "accuracy_harness: cannot write " << o_.lambda_csv_path << "\n";
      status = 1;
    }
    if (!o_.markdown_path.empty()) {
      std::ofstream md(o_.markdown_path);
      md << absl::StrFormat(
          "Setting: %d seeds (from %d) per mesh, holes %s, radius %s x sqrt(area), %s.\n\n",
          o_.num_seeds, o_.first_seed, o_.holes.ToString(), o_.radius.ToString(),
          DescribeOpenOptions(o_));
      for (const std::string& line : summary.lines) md << "- " << line << "\n";
      md << "\n";
      summary.per_mesh.PrintMarkdown(md);
      if (!o_.lambda_sweep.empty()) {
        md << "\nMean E_hole(open) over the configurations, per lambda:\n\n";
        LambdaTable().PrintMarkdown(md);
      }
      md << "\n<details><summary>All configurations</summary>\n\n";
      MakeRowTable(0, rows_.size()).PrintMarkdown(md);
      md << "\n</details>\n";
      if (!md) {
        std::cerr << "accuracy_harness: cannot write " << o_.markdown_path << "\n";
        status = 1;
      }
    }
    for (const Row& r : rows_) {
      if (!r.error.empty()) status = 1;
    }
    return status;
  }

  Options o_;
  std::vector<Row> rows_;
  std::map<std::string, double> baseline_;
};

}  // namespace
}  // namespace geodesic::bench

int main(int argc, char** argv) {
  absl::StatusOr<geodesic::bench::Options> options = geodesic::bench::ParseOptions(argc, argv);
  if (!options.ok()) {
    std::cerr << "accuracy_harness: " << options.status().message() << "\n\n"
              << geodesic::bench::kUsage;
    return 2;
  }
  return geodesic::bench::Harness(*std::move(options)).Run();
}
