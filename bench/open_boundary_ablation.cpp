// Measures what each design choice of the open-boundary solver buys: for every mesh of a folder
// and every seed, punch holes, then compare E_hole (mean relative error against plain FMM on the
// closed mesh) of plain FMM and of the open-boundary solver under several variants (crossing
// model, curvature gate, lambda), next to the baseline a user assembles (CGAL's refine-and-fair
// fill of every hole, then plain FMM; bench/cgal_hole_fill.h) in the same run. Prints the
// median, 90th percentile and worst ratio E_hole(X) / E_hole(fmm) of each over all
// configurations.
//
//   open_boundary_ablation [--meshes DIR] [--seeds N] [--holes K] [--radius R] [--verbose]
//                          [--lambda-sweep] [--csv FILE]
//
// --csv FILE also writes one row per configuration and variant (mesh, seed, variant, lambda,
// E_hole of plain FMM, of the variant and of the fill baseline), for plots
// (scripts/make-figures.sh draws Fig. 10).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/error_metrics.h"
#ifdef GEODESIC_HAVE_CGAL_FILL
#include "bench/cgal_hole_fill.h"
#endif
#include "core/hole_punching.h"
#include "core/mesh_io.h"
#include "core/prepared_mesh.h"

namespace geodesic {
namespace {

struct Variant {
  const char* name;
  OpenBoundaryOptions options;
};

std::vector<Variant> DesignVariants() {
  auto with = [](PatchModel model, double gate) {
    OpenBoundaryOptions o;
    o.patch_model = model;
    o.max_patch_curvature = gate;
    return o;
  };
  const double kNoGate = 1e9;
  auto strict = [&](double gate) {
    OpenBoundaryOptions o = with(PatchModel::kFairedFill, gate);
    o.cross_calibrated_saddles = false;
    return o;
  };
  return {
      {"boundary rule only (no crossing)", with(PatchModel::kNone, kNoGate)},
      {"intrinsic cap, no gate", with(PatchModel::kIntrinsicCap, kNoGate)},
      {"normal arc, no gate", with(PatchModel::kNormalArc, kNoGate)},
      {"tangent hinge, no gate", with(PatchModel::kTangentHinge, kNoGate)},
      {"conservative, no gate", with(PatchModel::kConservative, kNoGate)},
      {"intrinsic cap, |K| <= 1", with(PatchModel::kIntrinsicCap, 1.0)},
      {"normal arc, |K| <= 1", with(PatchModel::kNormalArc, 1.0)},
      {"conservative, |K| <= 1.5", with(PatchModel::kConservative, 1.5)},
      {"conservative, |K| <= 1", with(PatchModel::kConservative, 1.0)},
      {"faired fill, no gate", with(PatchModel::kFairedFill, kNoGate)},
      {"faired fill, |K| <= 1.5 strictly", strict(1.5)},
      {"faired fill, |K| <= 1 or calibrated saddle", with(PatchModel::kFairedFill, 1.0)},
      {"faired fill, |K| <= 2 or calibrated saddle", with(PatchModel::kFairedFill, 2.0)},
      {"faired fill, |K| <= 1.5 or calibrated saddle", with(PatchModel::kFairedFill, 1.5)},
      {"marched fill (default)", OpenBoundaryOptions{}},
  };
}

std::vector<Variant> LambdaVariants() {
  std::vector<Variant> variants;
  static const char* names[] = {"lambda 0", "lambda 0.25", "lambda 0.5", "lambda 0.75", "lambda 1"};
  for (int i = 0; i <= 4; ++i) {
    OpenBoundaryOptions o;
    o.lambda = 0.25 * i;
    variants.push_back({names[i], o});
  }
  return variants;
}

struct Summary {
  double median, p90, worst;
};
Summary Summarize(std::vector<double> ratios) {
  std::sort(ratios.begin(), ratios.end());
  const std::size_t n = ratios.size();
  return {ratios[n / 2], ratios[std::min(n - 1, n * 9 / 10)], ratios.back()};
}

// Deterministic source per seed (a multiplicative hash, identical on every platform).
VertexId SourceForSeed(std::uint64_t seed, std::size_t num_vertices) {
  return static_cast<VertexId>((seed * 0x9E3779B97F4A7C15ull >> 17) % num_vertices);
}

int Run(int argc, char** argv) {
  std::string folder = "../shared/meshes";
  int seeds = 6, holes = 3;
  double radius = 0.07;
  bool verbose = false, lambda_sweep = false;
  std::string csv_path;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "%s needs a value\n", arg.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (arg == "--meshes")
      folder = value();
    else if (arg == "--seeds")
      seeds = std::atoi(value().c_str());
    else if (arg == "--holes")
      holes = std::atoi(value().c_str());
    else if (arg == "--radius")
      radius = std::atof(value().c_str());
    else if (arg == "--verbose")
      verbose = true;
    else if (arg == "--lambda-sweep")
      lambda_sweep = true;
    else if (arg == "--csv")
      csv_path = value();
    else {
      std::fprintf(stderr, "unknown argument %s\n", arg.c_str());
      return 2;
    }
  }
  std::vector<std::filesystem::path> meshes;
  for (const auto& entry : std::filesystem::directory_iterator(folder)) {
    const std::string ext = entry.path().extension().string();
    if (entry.is_regular_file() && (ext == ".obj" || ext == ".off" || ext == ".ply")) {
      meshes.push_back(entry.path());
    }
  }
  std::sort(meshes.begin(), meshes.end());
  const std::vector<Variant> variants = lambda_sweep ? LambdaVariants() : DesignVariants();
  // One row per variant, then the fill baseline's.
  std::vector<std::vector<double>> ratios(variants.size() + 1);
  std::vector<std::vector<double>> mean_error(variants.size() + 1);
  std::ofstream csv;
  if (!csv_path.empty()) {
    csv.open(csv_path);
    if (!csv) {
      std::fprintf(stderr, "cannot open %s for writing\n", csv_path.c_str());
      return 1;
    }
    csv << "mesh,seed,variant,lambda,e_hole_fmm,e_hole_open,e_hole_fill\n";
    csv.precision(9);
  }
  std::printf("%d holes of radius %.3f sqrt(area), %d seeds per mesh, meshes from %s\n", holes,
              radius, seeds, folder.c_str());
  for (const auto& path : meshes) {
    absl::StatusOr<TriangleMesh> mesh = LoadMesh(path.string());
    if (!mesh.ok()) {
      std::fprintf(stderr, "skipping %s: %s\n", path.c_str(),
                   std::string(mesh.status().message()).c_str());
      continue;
    }
    const FastMarchingSolver closed_solver(*mesh);
    std::vector<std::vector<double>> per_mesh(variants.size());
    for (int seed = 1; seed <= seeds; ++seed) {
      const VertexId source = SourceForSeed(seed, mesh->num_vertices());
      HolePunchOptions punch;
      punch.num_holes = holes;
      punch.radius_fraction = radius;
      punch.seed = seed;
      punch.keep_vertex = source;
      absl::StatusOr<PunchedMesh> holed = PunchHoles(*mesh, punch);
      if (!holed.ok()) {
        std::printf("  %s seed %d: %s\n", path.stem().c_str(), seed,
                    std::string(holed.status().message()).c_str());
        continue;
      }
      const SurfacePoint closed_source = SurfacePoint::AtVertex(source);
      const DistanceField closed = *closed_solver.Compute({&closed_source, 1});
      const std::vector<VertexId> original = holed->original_vertex;
      auto prepared = PreparedMesh::Create(std::move(holed->mesh));
      const SurfacePoint s = SurfacePoint::AtVertex(*holed->kept_vertex);
      const DistanceField fmm = *prepared->fast_marching().Compute({&s, 1});
      const double e_fmm = MeanRelativeError(fmm.distance, closed.distance, original).mean;
      if (verbose)
        std::printf("  %-12s seed %d E_fmm %.4f%%", path.stem().c_str(), seed, 100 * e_fmm);
      double e_fill = NAN;
#ifdef GEODESIC_HAVE_CGAL_FILL
      if (absl::StatusOr<std::vector<double>> filled =
              bench::MarchOnCgalFill(prepared->mesh(), {&s, 1});
          filled.ok()) {
        e_fill = MeanRelativeError(*filled, closed.distance, original).mean;
        ratios.back().push_back(e_fill / e_fmm);
        mean_error.back().push_back(e_fill);
      }
#endif
      for (std::size_t k = 0; k < variants.size(); ++k) {
        const OpenBoundaryField open =
            *prepared->open_boundary().Compute({&s, 1}, fmm, variants[k].options);
        const double e_open = MeanRelativeError(open.distance, closed.distance, original).mean;
        ratios[k].push_back(e_open / e_fmm);
        per_mesh[k].push_back(e_open / e_fmm);
        mean_error[k].push_back(e_open);
        if (verbose) std::printf(" %.3f", e_open / e_fmm);
        if (csv.is_open()) {
          csv << path.stem().string() << ',' << seed << ",\"" << variants[k].name << "\","
              << variants[k].options.lambda << ',' << e_fmm << ',' << e_open << ',' << e_fill
              << '\n';
        }
      }
      if (verbose) std::printf("\n");
    }
    if (lambda_sweep && !per_mesh[0].empty()) {
      std::printf("  %-12s median ratio by lambda:", path.stem().c_str());
      for (const auto& r : per_mesh) std::printf(" %.3f", Summarize(r).median);
      std::printf("\n");
    }
  }
  std::printf(
      "\n| variant | configurations | mean E_hole (open) | median ratio | p90 ratio | worst ratio "
      "|\n");
  std::printf("|---|---:|---:|---:|---:|---:|\n");
  for (std::size_t k = 0; k < ratios.size(); ++k) {
    if (ratios[k].empty()) continue;
    const Summary s = Summarize(ratios[k]);
    double mean = 0;
    for (double e : mean_error[k]) mean += e / mean_error[k].size();
    std::printf("| %s | %zu | %.4f %% | %.3f | %.3f | %.3f |\n",
                k < variants.size() ? variants[k].name : "CGAL fill + plain FMM (baseline)",
                ratios[k].size(), 100 * mean, s.median, s.p90, s.worst);
  }
  if (csv.is_open()) {
    csv.close();
    if (!csv) {
      std::fprintf(stderr, "failed writing %s\n", csv_path.c_str());
      return 1;
    }
  }
  return 0;
}

}  // namespace
}  // namespace geodesic

int main(int argc, char** argv) { return geodesic::Run(argc, argv); }
