// Crossing accuracy: how well each model of the missing patch predicts the distance between two
// rim vertices of a hole, against the distance between the same vertices on the closed mesh
// (plain FMM on M, the field E_hole compares with).
//
//   crossing_accuracy [--meshes DIR] [--seeds N] [--holes N] [--radius R] [--pairs-per-hole N]
//
// For every hole of every configuration, up to --pairs-per-hole rim vertices p (evenly spread
// along the loop) are marched on the closed mesh, and every other rim vertex q of the loop
// gives one pair. Printed per model: the median and mean signed relative error
// (L(p, q) - D_M(p, q)) / D_M(p, q), the mean absolute one, and the share of pairs where the
// model is more than 1 % short (an undershoot lets distance cross too cheaply, which is what
// makes the open-boundary field worse than plain FMM).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "bench/bench_common.h"
#include "core/boundary_analysis.h"
#include "core/fast_marching.h"
#include "core/hole_fill.h"
#include "core/hole_model.h"
#include "core/mesh_io.h"

namespace geodesic {
namespace {

struct ModelErrors {
  const char* name;
  PatchModel model;
  std::vector<double> signed_errors;
  std::vector<double> per_hole_mean;  // mean |error| of each hole
};

int Run(int argc, char** argv) {
  std::string folder = bench::kDefaultMeshDir;
  int seeds = 4, pairs_per_hole = 8;
  std::string holes_text = "3", radius_text = "0.07";
  bool per_hole = false;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (i + 1 >= argc) {
      std::fprintf(stderr, "%s needs a value\n", arg.c_str());
      return 2;
    }
    const std::string value = argv[++i];
    if (arg == "--meshes")
      folder = value;
    else if (arg == "--seeds")
      seeds = std::atoi(value.c_str());
    else if (arg == "--holes")
      holes_text = value;
    else if (arg == "--radius")
      radius_text = value;
    else if (arg == "--per-hole")
      per_hole = value == "1";
    else if (arg == "--pairs-per-hole")
      pairs_per_hole = std::atoi(value.c_str());
    else {
      std::fprintf(stderr, "unknown argument %s\n", arg.c_str());
      return 2;
    }
  }
  const absl::StatusOr<bench::ValueSpec> holes = bench::ParseValueSpec(holes_text, true);
  const absl::StatusOr<bench::ValueSpec> radius = bench::ParseValueSpec(radius_text, false);
  if (!holes.ok() || !radius.ok()) {
    std::fprintf(stderr, "bad --holes or --radius\n");
    return 2;
  }
  absl::StatusOr<std::vector<bench::MeshFile>> files = bench::ListMeshFiles(folder, {});
  if (!files.ok()) {
    std::fprintf(stderr, "%s\n", std::string(files.status().message()).c_str());
    return 1;
  }
  std::vector<ModelErrors> models = {{"intrinsic cap", PatchModel::kIntrinsicCap, {}, {}},
                                     {"normal arc", PatchModel::kNormalArc, {}, {}},
                                     {"tangent hinge", PatchModel::kTangentHinge, {}, {}},
                                     {"conservative", PatchModel::kConservative, {}, {}},
                                     {"faired fill", PatchModel::kFairedFill, {}, {}}};
  std::printf("holes %s of radius %s sqrt(area), %d seeds per mesh, meshes from %s\n",
              holes->ToString().c_str(), radius->ToString().c_str(), seeds, folder.c_str());
  for (const bench::MeshFile& file : *files) {
    absl::StatusOr<TriangleMesh> mesh = LoadMesh(file.path);
    if (!mesh.ok()) continue;
    const FastMarchingSolver closed(*mesh);
    std::vector<double> mesh_abs(models.size(), 0.0);
    std::size_t mesh_pairs = 0;
    for (int seed = 1; seed <= seeds; ++seed) {
      absl::StatusOr<bench::HoledConfiguration> config = bench::PunchHolesForSeed(
          *mesh, seed, static_cast<int>(holes->ForSeed(seed, bench::kHolesCountSalt)[0]),
          radius->ForSeed(seed, bench::kHoleRadiusSalt)[0]);
      if (!config.ok()) continue;
      const TriangleMesh& holed = config->punched.mesh;
      const std::vector<VertexId>& original = config->punched.original_vertex;
      const MeshAnalysis analysis = AnalyzeMesh(holed);
      for (const BoundaryLoop& loop : analysis.boundary_loops) {
        const HoleModel hole(holed, loop);
        if (!hole.usable()) continue;
        const std::size_t n = loop.vertices.size();
        const std::size_t step = std::max<std::size_t>(1, n / pairs_per_hole);
        std::vector<double> hole_abs(models.size(), 0.0), hole_signed(models.size(), 0.0);
        std::size_t hole_pairs = 0;
        for (std::size_t i = 0; i < n; i += step) {
          const SurfacePoint p = SurfacePoint::AtVertex(original[loop.vertices[i]]);
          const DistanceField truth = *closed.Compute({&p, 1});
          for (std::size_t j = 0; j < n; ++j) {
            const double d = truth.distance[original[loop.vertices[j]]];
            if (!AcrossTheLoop(i, j, n) || !(d > 0)) continue;
            ++hole_pairs;
            for (std::size_t k = 0; k < models.size(); ++k) {
              const double e = (hole.PatchDistance(i, j, models[k].model) - d) / d;
              models[k].signed_errors.push_back(e);
              hole_abs[k] += std::abs(e);
              hole_signed[k] += e;
            }
          }
        }
        if (hole_pairs == 0) continue;
        if (per_hole) {
          std::printf("  %s seed %d loop of %zu, K %+.2f:", file.name.c_str(), seed, n,
                      hole.total_curvature());
          for (std::size_t k = 0; k < models.size(); ++k) {
            std::printf(" %s %+.1f%% (|%.1f%%|)", models[k].name, 100 * hole_signed[k] / hole_pairs,
                        100 * hole_abs[k] / hole_pairs);
          }
          std::printf("\n");
        }
        mesh_pairs += hole_pairs;
        for (std::size_t k = 0; k < models.size(); ++k) {
          models[k].per_hole_mean.push_back(hole_abs[k] / hole_pairs);
          mesh_abs[k] += hole_abs[k];
        }
      }
    }
    std::printf("%-12s", file.name.c_str());
    for (std::size_t k = 0; k < models.size(); ++k) {
      std::printf("  %s %.2f%%", models[k].name,
                  100 * mesh_abs[k] / std::max<std::size_t>(1, mesh_pairs));
    }
    std::printf("\n");
  }
  std::printf(
      "\n| model | pairs | median signed error | mean signed error | mean abs error | "
      "worst hole (mean abs) | pairs > 1 %% short |\n|---|---:|---:|---:|---:|---:|---:|\n");
  for (ModelErrors& m : models) {
    double sum = 0, abs_sum = 0;
    std::size_t short_count = 0;
    for (double e : m.signed_errors) {
      sum += e;
      abs_sum += std::abs(e);
      short_count += e < -0.01;
    }
    const double count = static_cast<double>(std::max<std::size_t>(1, m.signed_errors.size()));
    double worst_hole = 0;
    for (double e : m.per_hole_mean) worst_hole = std::max(worst_hole, e);
    std::printf("| %s | %zu | %+.2f %% | %+.2f %% | %.2f %% | %.2f %% | %.1f %% |\n", m.name,
                m.signed_errors.size(), 100 * bench::Median(m.signed_errors), 100 * sum / count,
                100 * abs_sum / count, 100 * worst_hole, 100 * short_count / count);
  }
  return 0;
}

}  // namespace
}  // namespace geodesic

int main(int argc, char** argv) { return geodesic::Run(argc, argv); }
