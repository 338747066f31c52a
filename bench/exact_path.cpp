// Exact geodesic paths (CGAL's Surface_mesh_shortest_path) from targets back to one source, as
// an OBJ polyline file in the layout `geodesic path` writes, so the two can be drawn side by
// side (`geodesic render --path`; scripts/make-figures.sh) and their lengths compared.
//
//   exact_path MESH --source V --target V [--target V ...] --output P.obj
//
// Prints one line per target: its exact length and the number of points of its path.
#include <cmath>
#include <cstdint>
#include <iostream>
#include <string>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_format.h"
#include "bench/exact_geodesics.h"
#include "core/mesh_io.h"
#include "core/path_io.h"

namespace geodesic::bench {
namespace {

constexpr char kUsage[] =
    "usage: exact_path MESH --source V --target V [--target V ...] --output P.obj\n";

int Fail(const std::string& message) {
  std::cerr << "exact_path: " << message << "\n";
  return 1;
}

int Run(int argc, char** argv) {
  std::string mesh_path, output;
  std::uint32_t source = 0;
  bool have_source = false;
  std::vector<VertexId> targets;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--help" || arg == "-h") {
      std::cout << kUsage;
      return 0;
    }
    if (arg.rfind("--", 0) != 0) {
      mesh_path = arg;
      continue;
    }
    if (i + 1 >= argc) return Fail(arg + " needs a value\n" + kUsage);
    const std::string value = argv[++i];
    std::uint32_t vertex = 0;
    if ((arg == "--source" || arg == "--target") && !absl::SimpleAtoi(value, &vertex)) {
      return Fail(absl::StrFormat("%s takes a vertex index, got '%s'", arg, value));
    }
    if (arg == "--source") {
      source = vertex;
      have_source = true;
    } else if (arg == "--target") {
      targets.push_back(vertex);
    } else if (arg == "--output") {
      output = value;
    } else {
      return Fail("unknown flag " + arg + "\n" + kUsage);
    }
  }
  if (mesh_path.empty() || !have_source || targets.empty() || output.empty()) {
    return Fail(std::string("missing arguments\n") + kUsage);
  }
  // Only .obj: CGAL's points carry no face, which .csv and .json would print.
  if (output.size() < 4 || output.substr(output.size() - 4) != ".obj") {
    return Fail("the output must be an .obj file, got '" + output + "'");
  }
  const absl::StatusOr<TriangleMesh> mesh = LoadMesh(mesh_path);
  if (!mesh.ok()) return Fail(std::string(mesh.status().message()));
  const absl::StatusOr<std::vector<ExactPath>> paths = ComputeExactPaths(*mesh, source, targets);
  if (!paths.ok()) return Fail(std::string(paths.status().message()));

  // As GeodesicPaths of positions only, so the .obj is written by the same code as
  // `geodesic path`'s (the faces and barycentric coordinates, which .obj does not carry, unset).
  std::vector<GeodesicPath> as_paths(paths->size());
  for (std::size_t i = 0; i < paths->size(); ++i) {
    const ExactPath& path = (*paths)[i];
    for (const Vec3& p : path.points) as_paths[i].points.push_back({.position = p});
    as_paths[i].length = path.length;
    std::cout << absl::StrFormat("target %d: exact length %.17g, %d points\n", targets[i],
                                 path.length, path.points.size());
  }
  if (absl::Status written = WritePaths(output, as_paths); !written.ok()) {
    return Fail(std::string(written.message()));
  }
  return 0;
}

}  // namespace
}  // namespace geodesic::bench

int main(int argc, char** argv) { return geodesic::bench::Run(argc, argv); }
