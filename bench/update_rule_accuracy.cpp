// Base accuracy of plain FMM on every closed mesh of a folder, from several sources each: the
// textbook planar update (no unfolding, as in geometry-central), the planar update with obtuse
// corners unfolded (Kimmel-Sethian), the virtual-source update without unfolding, and the default
// (virtual source, unfolded). The target compares the default with the textbook update.
//
//   update_rule_accuracy [--meshes DIR] [--meshes-list A,B] [--seeds N] [--first-seed S]
//                        [--cache-dir DIR] [--csv OUT] [--markdown OUT]
//
// E_exact = mean over vertices v != source of |D_fmm(v) - D_exact(v)| / D_exact(v), with
// D_exact from CGAL (bench/exact_geodesics.h). Sources are SourceFromSeed(seed), the same
// vertices the accuracy harness uses, so their exact fields are shared through the cache.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "bench/bench_common.h"
#include "bench/exact_geodesics.h"
#include "core/error_metrics.h"
#include "core/fast_marching.h"
#include "core/mesh_io.h"

namespace geodesic::bench {
namespace {

constexpr const char* kUsage =
    "usage: update_rule_accuracy [--meshes DIR] [--meshes-list A,B] [--seeds N (default 8)]\n"
    "                            [--first-seed S (default 1)] [--cache-dir DIR] [--csv OUT]\n"
    "                            [--markdown OUT] [--jobs N]\n"
    "--jobs N computes missing exact fields on N threads (default 1).\n";

// Targets: default E_exact <= 0.4 % on the bunny, >= 3x below the textbook update everywhere.
constexpr double kBunnyTarget = 0.004;
constexpr double kMinImprovement = 3.0;

struct Variant {
  const char* name;
  UpdateRule rule;
  bool unfold;
};
// The first is the textbook baseline, the last the solver's default.
constexpr Variant kVariants[] = {
    {"textbook planar", UpdateRule::kPlanar, false},
    {"planar, unfolded (KS)", UpdateRule::kPlanar, true},
    {"virtual source, not unfolded", UpdateRule::kVirtualSource, false},
    {"default (virtual source, unfolded)", UpdateRule::kVirtualSource, true},
};
constexpr std::size_t kNumVariants = std::size(kVariants);

struct SourceResult {
  VertexId source;
  double error[kNumVariants] = {};
  double ms[kNumVariants] = {};
  double planar() const { return error[0]; }
  double virtual_source() const { return error[kNumVariants - 1]; }
};

int Run(int argc, char** argv) {
  std::string mesh_dir = kDefaultMeshDir, cache_dir = DefaultExactCacheDir(), csv_path,
              markdown_path;
  std::vector<std::string> names;
  int num_seeds = 8, jobs = 1;
  long long first_seed = 1;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--help" || arg == "-h") {
      std::cout << kUsage;
      return 0;
    }
    if (i + 1 >= argc) {
      std::cerr << "update_rule_accuracy: " << arg << ": unknown argument or missing value\n"
                << kUsage;
      return 2;
    }
    const std::string value = argv[++i];
    if (arg == "--meshes") {
      mesh_dir = value;
    } else if (arg == "--meshes-list") {
      names = SplitList(value);
    } else if (arg == "--seeds") {
      if (!absl::SimpleAtoi(value, &num_seeds) || num_seeds < 1) {
        std::cerr << "update_rule_accuracy: --seeds must be a positive integer\n";
        return 2;
      }
    } else if (arg == "--first-seed") {
      if (!absl::SimpleAtoi(value, &first_seed) || first_seed < 0) {
        std::cerr << "update_rule_accuracy: --first-seed must be a non-negative integer\n";
        return 2;
      }
    } else if (arg == "--jobs") {
      if (!absl::SimpleAtoi(value, &jobs) || jobs < 1) {
        std::cerr << "update_rule_accuracy: --jobs must be a positive integer\n";
        return 2;
      }
    } else if (arg == "--cache-dir") {
      cache_dir = value;
    } else if (arg == "--csv") {
      csv_path = value;
    } else if (arg == "--markdown") {
      markdown_path = value;
    } else {
      std::cerr << "update_rule_accuracy: unknown argument " << arg << "\n" << kUsage;
      return 2;
    }
  }
  absl::StatusOr<std::vector<MeshFile>> meshes = ListMeshFiles(mesh_dir, names);
  if (!meshes.ok()) {
    std::cerr << "update_rule_accuracy: " << meshes.status().message() << "\n";
    return 1;
  }

  Table table({"mesh", "V", "obtuse tris %", "split corners", "sources",
               "textbook planar E_exact %", "planar unfolded %", "virtual not unfolded %",
               "default E_exact %", "textbook / default", "worst source ratio", "textbook ms",
               "default ms"});
  std::ofstream csv;
  if (!csv_path.empty()) {
    csv.open(csv_path);
    csv << "mesh,seed,source,e_exact_textbook,e_exact_planar_unfolded,e_exact_virtual_not_unfolded,"
           "e_exact_default,textbook_ms,default_ms\n";
  }
  std::vector<std::string> verdicts;
  std::vector<std::string> below_target_means, below_target_sources;
  for (const MeshFile& file : *meshes) {
    absl::StatusOr<TriangleMesh> mesh = LoadMesh(file.path);
    if (!mesh.ok()) {
      std::cerr << "update_rule_accuracy: " << file.name << ": " << mesh.status().message() << "\n";
      return 1;
    }
    std::cerr << "update_rule_accuracy: " << file.name << " (" << mesh->num_vertices()
              << " vertices)" << std::endl;
    const FastMarchingSolver solver(*mesh);
    if (jobs > 1 && !cache_dir.empty()) {
      std::vector<VertexId> sources;
      for (int k = 0; k < num_seeds; ++k) {
        sources.push_back(SourceFromSeed(*mesh, static_cast<std::uint64_t>(first_seed + k)));
      }
      if (absl::Status s = PrefillExactCache(*mesh, cache_dir, sources, jobs); !s.ok()) {
        std::cerr << "update_rule_accuracy: " << s.message() << "\n";
        return 1;
      }
    }
    ExactGeodesics exact(*mesh, cache_dir);
    std::vector<SourceResult> results;
    for (int k = 0; k < num_seeds; ++k) {
      const std::uint64_t seed = static_cast<std::uint64_t>(first_seed + k);
      SourceResult r;
      r.source = SourceFromSeed(*mesh, seed);
      std::cerr << "  source " << r.source << ": exact ... " << std::flush;
      absl::StatusOr<ExactField> truth = exact.FromVertex(r.source);
      if (!truth.ok()) {
        std::cerr << "\nupdate_rule_accuracy: " << truth.status().message() << "\n";
        return 1;
      }
      std::cerr << (truth->from_cache ? std::string("cached")
                                      : absl::StrFormat("%.1f s", truth->compute_seconds))
                << std::endl;
      const SurfacePoint s = SurfacePoint::AtVertex(r.source);
      for (std::size_t k = 0; k < kNumVariants; ++k) {
        FastMarchingOptions options;
        options.update_rule = kVariants[k].rule;
        options.unfold_obtuse_corners = kVariants[k].unfold;
        const auto start = std::chrono::steady_clock::now();
        absl::StatusOr<DistanceField> field = solver.Compute({&s, 1}, options);
        r.ms[k] =
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
                .count();
        if (!field.ok()) {
          std::cerr << "update_rule_accuracy: " << field.status().message() << "\n";
          return 1;
        }
        r.error[k] = MeanRelativeError(field->distance, truth->distance).mean;
      }
      if (csv.is_open()) {
        csv << absl::StrFormat("%s,%d,%u,%.9g,%.9g,%.9g,%.9g,%.3f,%.3f\n", file.name, seed,
                               r.source, r.error[0], r.error[1], r.error[2], r.error[3], r.ms[0],
                               r.ms[kNumVariants - 1]);
      }
      results.push_back(r);
    }
    double mean[kNumVariants] = {}, worst_ratio = INFINITY;
    std::vector<double> planar_ms, virtual_ms;
    for (const SourceResult& r : results) {
      for (std::size_t k = 0; k < kNumVariants; ++k) {
        mean[k] += r.error[k] / static_cast<double>(results.size());
      }
      worst_ratio = std::min(worst_ratio, r.planar() / r.virtual_source());
      planar_ms.push_back(r.ms[0]);
      virtual_ms.push_back(r.ms[kNumVariants - 1]);
    }
    const double planar = mean[0], virtual_source = mean[kNumVariants - 1];
    const double ratio = planar / virtual_source;
    if (!(ratio >= kMinImprovement)) {
      below_target_means.push_back(absl::StrFormat("%s %.2f", file.name, ratio));
    }
    if (!(worst_ratio >= kMinImprovement)) {
      below_target_sources.push_back(absl::StrFormat("%s %.2f", file.name, worst_ratio));
    }
    if (file.name == "bunny") {
      verdicts.push_back(absl::StrFormat("bunny: default E_exact %s %% (target <= %s %%): %s",
                                         Percent(virtual_source), Percent(kBunnyTarget, 1),
                                         virtual_source <= kBunnyTarget ? "met" : "NOT met"));
    }
    table.AddRow({file.name, absl::StrFormat("%u", mesh->num_vertices()),
                  Fixed(100.0 * static_cast<double>(solver.stencils().num_obtuse_corners()) /
                            static_cast<double>(mesh->num_faces()),
                        1),
                  absl::StrFormat("%u", solver.stencils().num_split_corners()),
                  absl::StrFormat("%u", results.size()), Percent(mean[0]), Percent(mean[1]),
                  Percent(mean[2]), Percent(mean[3]), Fixed(ratio, 2), Fixed(worst_ratio, 2),
                  Fixed(Median(planar_ms), 2), Fixed(Median(virtual_ms), 2)});
  }
  verdicts.push_back(absl::StrFormat(
      "default mean E_exact at least %gx below the textbook planar update on every mesh: %s",
      kMinImprovement,
      below_target_means.empty() ? std::string("met")
                                 : "NOT met (" + absl::StrJoin(below_target_means, ", ") + ")"));
  verdicts.push_back(absl::StrFormat(
      "... and for every single source: %s",
      below_target_sources.empty()
          ? std::string("yes")
          : "no (smallest per-source ratio: " + absl::StrJoin(below_target_sources, ", ") + ")"));

  table.PrintText(std::cout);
  std::cout << "E_exact: mean over sources of the mean relative error against CGAL exact "
               "distance; ratio of those means; worst source ratio = smallest per-source ratio; "
               "ms = median wall time of one single-threaded solve.\n";
  for (const std::string& v : verdicts) std::cout << v << "\n";
  if (!markdown_path.empty()) {
    std::ofstream md(markdown_path);
    md << absl::StrFormat("Sources: SourceFromSeed(seed) for seeds %d..%d on every mesh.\n\n",
                          first_seed, first_seed + num_seeds - 1);
    table.PrintMarkdown(md);
    md << "\n";
    for (const std::string& v : verdicts) md << "- " << v << "\n";
    if (!md) {
      std::cerr << "update_rule_accuracy: cannot write " << markdown_path << "\n";
      return 1;
    }
  }
  return 0;
}

}  // namespace
}  // namespace geodesic::bench

int main(int argc, char** argv) { return geodesic::bench::Run(argc, argv); }
