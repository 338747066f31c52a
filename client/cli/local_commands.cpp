// The commands that work on local files: info, compute, punch.
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "client/cli/arguments.h"
#include "client/cli/command_helpers.h"
#include "client/cli/commands.h"
#include "client/cli/fill_command.h"
#include "client/cli/matrix_command.h"
#include "client/cli/path_command.h"
#include "client/cli/progress.h"
#include "client/cli/render_command.h"
#include "core/boundary_analysis.h"
#include "core/distance_query.h"
#include "core/fast_marching.h"
#include "core/field_io.h"
#include "core/hole_punching.h"
#include "core/mesh_io.h"
#include "core/prepared_mesh.h"
#include "core/surface_point.h"

namespace geodesic::cli {
namespace {

// ------------------------------------------------------------------------------------- info --

constexpr absl::string_view kInfo = "geodesic info";

std::string JsonVec3(const Vec3& v) {
  return absl::StrCat("[", JsonNumber(v.x), ", ", JsonNumber(v.y), ", ", JsonNumber(v.z), "]");
}

void PrintAnalysisJson(const std::string& path, const MeshAnalysis& a) {
  std::string out = "{\n";
  absl::StrAppend(&out, "  \"mesh\": ", JsonString(path), ",\n");
  absl::StrAppend(&out, "  \"num_vertices\": ", a.num_vertices, ",\n");
  absl::StrAppend(&out, "  \"num_faces\": ", a.num_faces, ",\n");
  absl::StrAppend(&out, "  \"num_edges\": ", a.num_edges, ",\n");
  absl::StrAppend(&out, "  \"num_isolated_vertices\": ", a.num_isolated_vertices, ",\n");
  absl::StrAppend(&out, "  \"num_components\": ", a.num_components, ",\n");
  absl::StrAppend(&out, "  \"euler_characteristic\": ", a.euler_characteristic, ",\n");
  absl::StrAppend(&out, "  \"genus\": ", a.genus, ",\n");
  absl::StrAppend(&out, "  \"orientable\": ", a.orientable ? "true" : "false", ",\n");
  absl::StrAppend(&out, "  \"nonorientable_genus\": ", a.nonorientable_genus, ",\n");
  absl::StrAppend(&out, "  \"watertight\": ", a.watertight ? "true" : "false", ",\n");
  absl::StrAppend(&out, "  \"num_boundary_loops\": ", a.boundary_loops.size(), ",\n");
  absl::StrAppend(&out, "  \"boundary_loops\": [");
  for (std::size_t i = 0; i < a.boundary_loops.size(); ++i) {
    absl::StrAppend(&out, i == 0 ? "\n" : ",\n",
                    "    {\"num_vertices\": ", a.boundary_loops[i].vertices.size(),
                    ", \"perimeter\": ", JsonNumber(a.boundary_loops[i].perimeter), "}");
  }
  absl::StrAppend(&out, a.boundary_loops.empty() ? "],\n" : "\n  ],\n");
  absl::StrAppend(&out, "  \"bounding_box\": {\"min\": ", JsonVec3(a.bounding_box.min),
                  ", \"max\": ", JsonVec3(a.bounding_box.max),
                  ", \"diagonal\": ", JsonNumber(a.bounding_box.diagonal()), "},\n");
  absl::StrAppend(&out, "  \"mean_edge_length\": ", JsonNumber(a.mean_edge_length), ",\n");
  absl::StrAppend(&out, "  \"total_area\": ", JsonNumber(a.total_area), "\n");
  out += "}\n";
  std::cout << out;
}

void PrintAnalysisText(const std::string& path, const MeshAnalysis& a) {
  // A scanned mesh can have thousands of small holes; the text view lists the largest ones.
  constexpr std::size_t kLoopsListed = 20;
  const auto& box = a.bounding_box;
  std::string out;
  absl::StrAppendFormat(&out, "mesh: %s\n", path);
  absl::StrAppendFormat(&out, "vertices: %d (%d isolated)\n", a.num_vertices,
                        a.num_isolated_vertices);
  absl::StrAppendFormat(&out, "faces: %d\n", a.num_faces);
  absl::StrAppendFormat(&out, "edges: %d\n", a.num_edges);
  absl::StrAppendFormat(&out, "components: %d\n", a.num_components);
  absl::StrAppendFormat(&out, "euler characteristic: %d\n", a.euler_characteristic);
  absl::StrAppendFormat(&out, "genus: %d\n", a.genus);
  absl::StrAppend(&out, "orientable: ",
                  a.orientable
                      ? std::string("yes")
                      : absl::StrCat("no (non-orientable genus ", a.nonorientable_genus, ")"),
                  "\n");
  absl::StrAppendFormat(&out, "watertight: %s\n", a.watertight ? "yes" : "no");
  absl::StrAppendFormat(&out, "boundary loops: %d\n", a.boundary_loops.size());
  for (std::size_t i = 0; i < a.boundary_loops.size() && i < kLoopsListed; ++i) {
    absl::StrAppendFormat(&out, "  loop %d: %d vertices, perimeter %.6g\n", i,
                          a.boundary_loops[i].vertices.size(), a.boundary_loops[i].perimeter);
  }
  if (a.boundary_loops.size() > kLoopsListed) {
    absl::StrAppendFormat(&out, "  ... %d more (see --json)\n",
                          a.boundary_loops.size() - kLoopsListed);
  }
  absl::StrAppendFormat(
      &out, "bounding box: (%.6g, %.6g, %.6g) - (%.6g, %.6g, %.6g), diagonal %.6g\n", box.min.x,
      box.min.y, box.min.z, box.max.x, box.max.y, box.max.z, box.diagonal());
  absl::StrAppendFormat(&out, "mean edge length: %.6g\n", a.mean_edge_length);
  absl::StrAppendFormat(&out, "total area: %.6g\n", a.total_area);
  std::cout << out;
}

int RunInfo(const GlobalOptions&, std::span<const std::string> args) {
  std::string mesh_path;
  bool json = false;
  ArgumentParser parser(
      std::string(kInfo), "MESH [--json]",
      "Prints what the mesh is made of: counts, components, Euler characteristic\n"
      "and genus, whether it is watertight, its boundary loops (holes) with\n"
      "their vertex counts and perimeters, bounding box, mean edge length and\n"
      "surface area.");
  parser.AddPositional("MESH", "mesh file (.obj, .off, .ply or .stl)", &mesh_path);
  parser.AddSwitch("--json", "print one JSON object instead of text", &json);
  if (std::optional<int> exit = ParseOrExit(parser, kInfo, args)) return *exit;

  absl::StatusOr<TriangleMesh> mesh = LoadWithProgress(mesh_path);
  if (!mesh.ok()) return ReportFailure(kInfo, mesh.status());
  MeshAnalysis analysis;
  {
    ProgressLine progress("analysing mesh");
    analysis = AnalyzeMesh(*mesh);
  }
  if (json) {
    PrintAnalysisJson(mesh_path, analysis);
  } else {
    PrintAnalysisText(mesh_path, analysis);
  }
  return kExitSuccess;
}

// ---------------------------------------------------------------------------------- compute --

constexpr absl::string_view kCompute = "geodesic compute";

int RunCompute(const GlobalOptions&, std::span<const std::string> args) {
  std::string mesh_path;
  ComputeFlags flags;

  ArgumentParser parser(
      std::string(kCompute),
      "MESH --source V [--source V ...] [--source-point F:b0,b1,b2]\n"
      "       --method fmm|open-boundary [--lambda L] [--max-distance D] --output FILE\n"
      "       [--shadow-output FILE] [--target V ...] [--target-point F:b0,b1,b2 ...]",
      "Computes the geodesic distance from the sources to every vertex and writes it to FILE,\n"
      "in the format its extension names:\n"
      "  .txt  one value per line in vertex order, 'inf' where unreached\n"
      "  .csv  header 'vertex,distance', then one 'vertex,value' row per vertex\n"
      "  .npy  NumPy float64 array of shape (num_vertices,)\n"
      "  .ply  the mesh with a per-vertex 'distance' property and colours\n"
      "Methods: 'fmm' is plain fast marching, whose paths bend around holes; 'open-boundary'\n"
      "propagates distance across holes (the shadow region behind them is re-marched).\n"
      "--shadow-output writes one 0/1 per vertex: the shadow region re-marched by\n"
      "open-boundary; for fmm, the reference field's boundary shadow (the vertices whose\n"
      "value came through a restart at a boundary vertex), all zeros on a closed mesh.\n"
      "At least one source is needed (--source or --source-point).\n"
      "With --target / --target-point, FILE holds the values at those points only, in the\n"
      "order given (.txt, .npy, or .csv with a 'target,distance' header; a face point's value\n"
      "blends its corners'), exactly the full field's values; the march stops once they are\n"
      "final (except open-boundary on a mesh with holes, which marches the whole mesh).");
  parser.AddPositional("MESH", "mesh file (.obj, .off, .ply or .stl)", &mesh_path);
  AddComputeFlags(parser, flags);
  if (std::optional<int> exit = ParseOrExit(parser, kCompute, args)) return *exit;

  // Everything that can be checked without the mesh is a usage error.
  auto usage = [&](std::string message) {
    return ReportUsageError(kCompute, absl::InvalidArgumentError(message), parser.UsageLine());
  };
  absl::StatusOr<DistanceOptions> checked = CheckComputeFlags(flags);
  if (!checked.ok()) return usage(std::string(checked.status().message()));
  const DistanceOptions options = *checked;

  const Clock::time_point start = Clock::now();
  absl::StatusOr<TriangleMesh> loaded = LoadWithProgress(mesh_path);
  if (!loaded.ok()) return ReportFailure(kCompute, loaded.status());
  const double load_ms = MillisecondsSince(start);

  // Face points first, then vertices.
  std::vector<SurfacePoint> sources = flags.face_points;
  for (std::uint64_t v : flags.source_vertices) {
    if (v >= loaded->num_vertices()) {
      return ReportFailure(kCompute,
                           absl::InvalidArgumentError(absl::StrFormat(
                               "source vertex %d is out of range: the mesh has %d vertices", v,
                               loaded->num_vertices())));
    }
    sources.push_back(SurfacePoint::AtVertex(static_cast<VertexId>(v)));
  }
  for (const SurfacePoint& source : sources) {
    if (absl::Status status = ValidateSurfacePoint(*loaded, source); !status.ok()) {
      return ReportFailure(kCompute, status);
    }
  }
  if (absl::Status status = ValidateTargets(*loaded, flags.targets); !status.ok()) {
    return ReportFailure(kCompute, status);
  }

  Clock::time_point phase = Clock::now();
  std::shared_ptr<const PreparedMesh> prepared;
  {
    ProgressLine progress("preparing mesh");
    prepared = PreparedMesh::Create(*std::move(loaded));
  }
  const double prepare_ms = MillisecondsSince(phase);
  const TriangleMesh& mesh = prepared->mesh();

  // Plain FMM is the reference alone. An open-boundary query marches that reference beside its
  // march over the filled domain (core/distance_query.h, AnswerWithNewReference: on two threads
  // or more, the two at once), so its time is that of both together.
  phase = Clock::now();
  absl::StatusOr<DistanceAnswer> answer;
  {
    ProgressLine progress(options.method == DistanceMethod::kOpenBoundary
                              ? "computing open-boundary distance"
                              : "computing fast marching");
    std::shared_ptr<const DistanceField> reference;  // not cached: one query per run
    answer = AnswerWithNewReference(*prepared, sources, options, {},
                                    TargetStopVertices(*prepared, options.method, flags.targets),
                                    &reference);
  }
  if (answer.ok() && !flags.targets.empty()) {
    if (absl::Status status = RestrictToTargets(mesh, flags.targets, *answer); !status.ok()) {
      answer = status;
    }
  }
  if (!answer.ok()) return ReportFailure(kCompute, answer.status());
  const double compute_ms = MillisecondsSince(phase);

  {
    ProgressLine progress(absl::StrCat("writing ", flags.output_path));
    if (absl::Status status = WriteField(flags.output_path, answer->distance(), &mesh,
                                         flags.targets.empty() ? "vertex" : "target");
        !status.ok()) {
      return ReportFailure(kCompute, status);
    }
    if (!flags.shadow_path.empty()) {
      if (absl::Status status = WriteMask(flags.shadow_path, answer->shadow()); !status.ok()) {
        return ReportFailure(kCompute, status);
      }
    }
  }

  const std::string time_line = absl::StrFormat(
      "time: load %.1f ms, prepare %.1f ms, %s %.1f ms", load_ms, prepare_ms,
      options.method == DistanceMethod::kOpenBoundary ? "open-boundary (with its fmm reference)"
                                                      : "fmm",
      compute_ms);
  const std::string summary = FormatComputeSummary({.options = options,
                                                    .mesh = mesh_path,
                                                    .num_vertices = mesh.num_vertices(),
                                                    .num_faces = mesh.num_faces(),
                                                    .time_line = time_line,
                                                    .distance = answer->distance(),
                                                    .unreached_count = answer->unreached_count,
                                                    .shadow_count = answer->shadow_count,
                                                    .corrected_count = answer->corrected_count},
                                                   flags);
  std::cout << summary;
  return kExitSuccess;
}

// ------------------------------------------------------------------------------------ punch --

constexpr absl::string_view kPunch = "geodesic punch";

absl::Status WriteVertexMap(const std::string& path, const std::vector<VertexId>& original) {
  std::ofstream out(path);
  if (!out) return absl::PermissionDeniedError(absl::StrCat("cannot open ", path, " for writing"));
  std::string text;
  text.reserve(original.size() * 7);
  for (VertexId v : original) absl::StrAppend(&text, v, "\n");
  out << text;
  out.close();
  if (!out) return absl::DataLossError(absl::StrCat("failed writing ", path));
  return absl::OkStatus();
}

int RunPunch(const GlobalOptions&, std::span<const std::string> args) {
  std::string mesh_path, output_path, map_path;
  HolePunchOptions options;
  std::uint64_t keep = 0;
  ArgumentParser parser(
      std::string(kPunch), "MESH --holes K --radius R --seed S --keep V --output OUT --map MAP",
      "Punches K holes into MESH: removes K geodesic balls of radius R * sqrt(surface area)\n"
      "around centres drawn with seed S, none touching vertex V, then keeps the largest\n"
      "manifold component. Centres are more than 2R + one mean edge length apart, so holes\n"
      "never merge. Writes the holed mesh to OUT (format by extension: .obj .off .ply .stl)\n"
      "and to MAP one line per vertex of OUT: its index in MESH. The last line printed ends\n"
      "with the new index of V.");
  parser.AddPositional("MESH", "mesh file (.obj, .off, .ply or .stl), usually closed", &mesh_path);
  parser.AddInt("--holes", "K", "number of holes, at least 1 (default 3)", &options.num_holes);
  parser.AddDouble("--radius", "R",
                   "hole radius as a fraction of sqrt(surface area), in (0, 0.5] (default 0.08)",
                   &options.radius_fraction);
  parser.AddUint64("--seed", "S", "random seed for the hole centres (default 1)", &options.seed);
  parser.AddUint64("--keep", "V", "vertex no hole may touch; it stays interior", &keep,
                   /*required=*/true);
  parser.AddString("--output", "OUT", "holed mesh output", &output_path, /*required=*/true);
  parser.AddString("--map", "MAP", "vertex map output", &map_path, /*required=*/true);
  if (std::optional<int> exit = ParseOrExit(parser, kPunch, args)) return *exit;

  auto usage = [&](std::string message) {
    return ReportUsageError(kPunch, absl::InvalidArgumentError(message), parser.UsageLine());
  };
  if (options.num_holes < 1) {
    return usage(absl::StrCat("bad value for --holes: ", options.num_holes, " is below 1"));
  }
  if (!(options.radius_fraction > 0 && options.radius_fraction <= 0.5)) {
    return usage(
        absl::StrCat("bad value for --radius: ", options.radius_fraction, " is not in (0, 0.5]"));
  }
  if (!IsSupportedMeshFormat(LowerCaseExtension(output_path))) {
    return usage(absl::StrCat("bad value for --output: '", output_path,
                              "' does not end in .obj, .off, .ply or .stl"));
  }

  absl::StatusOr<TriangleMesh> mesh = LoadWithProgress(mesh_path);
  if (!mesh.ok()) return ReportFailure(kPunch, mesh.status());
  if (keep >= mesh->num_vertices()) {
    return ReportFailure(kPunch, absl::InvalidArgumentError(absl::StrFormat(
                                     "keep vertex %d is out of range: the mesh has %d vertices",
                                     keep, mesh->num_vertices())));
  }
  options.keep_vertex = static_cast<VertexId>(keep);

  absl::StatusOr<PunchedMesh> punched;
  {
    ProgressLine progress("punching holes");
    punched = PunchHoles(*mesh, options);
  }
  if (!punched.ok()) return ReportFailure(kPunch, punched.status());
  {
    ProgressLine progress(absl::StrCat("writing ", output_path));
    if (absl::Status status = WriteMesh(punched->mesh, output_path); !status.ok()) {
      return ReportFailure(kPunch, status);
    }
    if (absl::Status status = WriteVertexMap(map_path, punched->original_vertex); !status.ok()) {
      return ReportFailure(kPunch, status);
    }
  }

  const MeshAnalysis analysis = AnalyzeMesh(punched->mesh);
  std::string summary;
  absl::StrAppendFormat(&summary, "punched %d holes of radius %g * sqrt(area), seed %d\n",
                        options.num_holes, options.radius_fraction, options.seed);
  absl::StrAppendFormat(&summary, "hole centres (vertices of %s): %s\n", mesh_path,
                        absl::StrJoin(punched->hole_centers, " "));
  absl::StrAppendFormat(&summary, "vertices: %d -> %d, faces: %d -> %d, boundary loops: %d\n",
                        mesh->num_vertices(), punched->mesh.num_vertices(), mesh->num_faces(),
                        punched->mesh.num_faces(), analysis.boundary_loops.size());
  absl::StrAppendFormat(&summary, "wrote %s and %s\n", output_path, map_path);
  // Scripts read the last integer of this last line.
  absl::StrAppendFormat(&summary, "keep vertex %d is now vertex %d\n", keep, *punched->kept_vertex);
  std::cout << summary;
  return kExitSuccess;
}

constexpr Command kLocalCommands[] = {
    {"info", "print a mesh's boundary analysis (counts, genus, holes, size)", RunInfo},
    {"compute", "compute geodesic distance from sources (fmm or open-boundary)", RunCompute},
    {"punch", "punch geodesic holes into a mesh, with a vertex map back to it", RunPunch},
    {"render", "draw fields on a mesh as a PNG: colour map, isolines, panels", RunRender},
    {"fill", "fill a mesh's holes with faired patches and write the filled mesh", RunFill},
    {"matrix", "distances from sources to targets as a matrix (.npy or .csv)", RunMatrix},
    {"path", "geodesic paths from targets to their nearest source (.obj, .csv or .json)", RunPath},
};

}  // namespace

std::span<const Command> LocalCommands() { return kLocalCommands; }

}  // namespace geodesic::cli
