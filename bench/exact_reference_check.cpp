// Checks the exact-geodesics ground truth (CGAL) against independent exact distances: the
// libgeodesic reference files (column 1: exact polyhedral distance by Surazhsky's MMP,
// column 2: Kimmel-Sethian fast marching by Peyre), and prints their agreement.
//
//   exact_reference_check [--reference-dir DIR] [--cache-dir DIR] [--no-cache] [--markdown OUT]
//
// For every NAME.ref with a NAME.source in the reference folder (default
// ../shared/meshes/reference beside the checkout), the mesh is NAME.obj in the folder above it.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "absl/strings/str_format.h"
#include "bench/bench_common.h"
#include "bench/exact_geodesics.h"
#include "core/error_metrics.h"
#include "core/mesh_io.h"

namespace geodesic::bench {
namespace {

struct ReferenceFile {
  std::vector<double> exact;          // column 1
  std::vector<double> reference_fmm;  // column 2
};

absl::StatusOr<ReferenceFile> ReadReference(const std::string& path) {
  std::ifstream in(path);
  if (!in) return absl::NotFoundError(absl::StrFormat("cannot open %s", path));
  int columns = 0;
  std::size_t rows = 0;
  std::string name1, name2;
  if (!(in >> columns >> rows >> name1 >> name2) || columns != 2) {
    return absl::InvalidArgumentError(
        absl::StrFormat("%s: expected a header '2 ROWS' and two column names", path));
  }
  ReferenceFile ref;
  ref.exact.resize(rows);
  ref.reference_fmm.resize(rows);
  for (std::size_t i = 0; i < rows; ++i) {
    if (!(in >> ref.exact[i] >> ref.reference_fmm[i])) {
      return absl::InvalidArgumentError(absl::StrFormat("%s: row %u is missing or bad", path, i));
    }
  }
  return ref;
}

// The libgeodesic .source format: a count, then "1 V" per source with V 1-based.
absl::StatusOr<VertexId> ReadSingleSource(const std::string& path) {
  std::ifstream in(path);
  int count = 0, kind = 0;
  long long vertex = 0;
  if (!(in >> count >> kind >> vertex) || count != 1 || vertex < 1) {
    return absl::InvalidArgumentError(
        absl::StrFormat("%s: expected '1' then '1 V' with a 1-based vertex V", path));
  }
  return static_cast<VertexId>(vertex - 1);
}

int Run(int argc, char** argv) {
  std::string reference_dir = std::string(kDefaultMeshDir) + "/reference";
  std::string cache_dir = DefaultExactCacheDir();
  std::string markdown_path;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::cerr << arg << " needs a value\n";
        std::exit(2);
      }
      return argv[++i];
    };
    if (arg == "--reference-dir") {
      reference_dir = value();
    } else if (arg == "--cache-dir") {
      cache_dir = value();
    } else if (arg == "--no-cache") {
      cache_dir.clear();
    } else if (arg == "--markdown") {
      markdown_path = value();
    } else if (arg == "--help" || arg == "-h") {
      std::cout << "usage: exact_reference_check [--reference-dir DIR] [--cache-dir DIR] "
                   "[--no-cache] [--markdown OUT]\n";
      return 0;
    } else {
      std::cerr << "unknown argument " << arg << "\n";
      return 2;
    }
  }

  std::vector<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator(reference_dir)) {
    if (entry.path().extension() != ".ref") continue;
    const std::string stem = entry.path().stem().string();
    if (std::filesystem::exists(reference_dir + "/" + stem + ".source")) names.push_back(stem);
  }
  std::sort(names.begin(), names.end());
  if (names.empty()) {
    std::cerr << "no NAME.ref with NAME.source in " << reference_dir << "\n";
    return 1;
  }

  Table table({"mesh", "V", "source (0-based)", "max |CGAL - MMP|", "mean |CGAL - MMP|",
               "max rel. diff", "max distance", "CGAL s", "E_exact of ref. FMM (col. 2)"});
  bool all_agree = true;
  for (const std::string& name : names) {
    const std::string mesh_path =
        (std::filesystem::path(reference_dir).parent_path() / (name + ".obj")).string();
    absl::StatusOr<TriangleMesh> mesh = LoadMesh(mesh_path);
    absl::StatusOr<ReferenceFile> ref = ReadReference(reference_dir + "/" + name + ".ref");
    absl::StatusOr<VertexId> source = ReadSingleSource(reference_dir + "/" + name + ".source");
    for (const absl::Status& s : {mesh.status(), ref.status(), source.status()}) {
      if (!s.ok()) {
        std::cerr << name << ": " << s << "\n";
        return 1;
      }
    }
    if (ref->exact.size() != mesh->num_vertices()) {
      std::cerr << name << ": the reference has " << ref->exact.size() << " rows but the mesh has "
                << mesh->num_vertices() << " vertices\n";
      return 1;
    }
    ExactGeodesics exact(*mesh, cache_dir);
    std::cerr << "exact_reference_check: " << name << " (" << mesh->num_vertices()
              << " vertices), source " << *source << " ...\n";
    absl::StatusOr<ExactField> field = exact.FromVertex(*source);
    if (!field.ok()) {
      std::cerr << name << ": " << field.status() << "\n";
      return 1;
    }
    double max_abs = 0, sum_abs = 0, max_rel = 0, max_distance = 0;
    for (std::size_t v = 0; v < mesh->num_vertices(); ++v) {
      const double diff = std::abs(field->distance[v] - ref->exact[v]);
      max_abs = std::max(max_abs, diff);
      sum_abs += diff;
      if (ref->exact[v] > 0) max_rel = std::max(max_rel, diff / ref->exact[v]);
      max_distance = std::max(max_distance, ref->exact[v]);
    }
    // Agreement to round-off: 1e-12 of the largest distance is far above double round-off
    // accumulated along a path, and far below any algorithmic difference.
    if (!(max_abs <= 1e-12 * max_distance)) all_agree = false;
    const RelativeError fmm_error = MeanRelativeError(ref->reference_fmm, field->distance);
    table.AddRow({name, absl::StrFormat("%u", mesh->num_vertices()), absl::StrFormat("%u", *source),
                  absl::StrFormat("%.2e", max_abs),
                  absl::StrFormat("%.2e", sum_abs / static_cast<double>(mesh->num_vertices())),
                  absl::StrFormat("%.2e", max_rel), absl::StrFormat("%.4f", max_distance),
                  field->from_cache ? "cached" : absl::StrFormat("%.1f", field->compute_seconds),
                  Percent(fmm_error.mean) + " %"});
  }
  table.PrintText(std::cout);
  std::cout << (all_agree ? "CGAL agrees with MMP to round-off (max |diff| <= 1e-12 * max distance)"
                          : "DISAGREEMENT: CGAL differs from MMP beyond round-off")
            << "\n";
  if (!markdown_path.empty()) {
    std::ofstream md(markdown_path);
    table.PrintMarkdown(md);
    if (!md) {
      std::cerr << "cannot write " << markdown_path << "\n";
      return 1;
    }
  }
  return all_agree ? 0 : 1;
}

}  // namespace
}  // namespace geodesic::bench

int main(int argc, char** argv) { return geodesic::bench::Run(argc, argv); }
