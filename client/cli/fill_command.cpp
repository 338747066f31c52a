#include "client/cli/fill_command.h"

#include <iostream>
#include <memory>
#include <optional>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "client/cli/arguments.h"
#include "client/cli/command_helpers.h"
#include "client/cli/progress.h"
#include "core/boundary_analysis.h"
#include "core/fast_marching.h"
#include "core/filled_domain.h"
#include "core/mesh_io.h"

namespace geodesic::cli {

namespace {
constexpr absl::string_view kFill = "geodesic fill";
}  // namespace

int RunFill(const GlobalOptions&, std::span<const std::string> args) {
  std::string mesh_path, output_path;
  FilledDomainOptions options;
  int continuity = options.continuity;
  ArgumentParser parser(
      std::string(kFill), "MESH --output OUT [--continuity 1|2]",
      "Fills the holes of MESH with faired patches, the fills open-boundary distance marches\n"
      "across, and writes the filled mesh to OUT (format by extension: .obj .off .ply .stl).\n"
      "The mesh's vertices come first, in their order, then the fills' new vertices; the\n"
      "mesh's faces come first too. A loop is left open when its fill fails or would cover\n"
      "more than a quarter of the mesh's area (the border of an open surface); the summary\n"
      "says which and why.");
  parser.AddPositional("MESH", "mesh file (.obj, .off, .ply or .stl) with holes", &mesh_path);
  parser.AddString("--output", "OUT", "filled mesh output", &output_path, /*required=*/true);
  parser.AddInt("--continuity", "C",
                "1: the fill continues the surface's tangent plane (default); 2: also its "
                "curvature",
                &continuity);
  if (std::optional<int> exit = ParseOrExit(parser, kFill, args)) return *exit;
  if (continuity != 1 && continuity != 2) {
    return ReportUsageError(kFill,
                            absl::InvalidArgumentError(absl::StrCat(
                                "bad value for --continuity: ", continuity, " is not 1 or 2")),
                            parser.UsageLine());
  }
  options.continuity = continuity;
  if (absl::Status status = CheckMeshOutputPath(output_path); !status.ok()) {
    return ReportUsageError(kFill, status, parser.UsageLine());
  }

  absl::StatusOr<TriangleMesh> mesh = LoadWithProgress(mesh_path);
  if (!mesh.ok()) return ReportFailure(kFill, mesh.status());
  const MeshAnalysis analysis = AnalyzeMesh(*mesh);
  // The domain reads the mesh and its marching stencils in place: the solver outlives it.
  std::unique_ptr<const FastMarchingSolver> solver;
  absl::StatusOr<std::unique_ptr<const FilledDomain>> domain;
  absl::StatusOr<TriangleMesh> filled_mesh;
  {
    ProgressLine progress("filling holes");
    solver = std::make_unique<const FastMarchingSolver>(*mesh);
    domain = FilledDomain::Build(*solver, analysis, options);
    if (domain.ok()) filled_mesh = (*domain)->FilledMesh();
  }
  if (!domain.ok()) return ReportFailure(kFill, domain.status());
  if (!filled_mesh.ok()) return ReportFailure(kFill, filled_mesh.status());
  {
    ProgressLine progress(absl::StrCat("writing ", output_path));
    if (absl::Status status = WriteMesh(*filled_mesh, output_path); !status.ok()) {
      return ReportFailure(kFill, status);
    }
  }
  std::string summary;
  std::size_t filled = 0;
  for (const DomainHole& hole : (*domain)->holes()) {
    const BoundaryLoop& loop = analysis.boundary_loops[hole.loop];
    if (hole.filled) {
      ++filled;
      absl::StrAppendFormat(&summary,
                            "loop %d (%d rim vertices, perimeter %g): filled with %d vertices, "
                            "%d faces\n",
                            hole.loop, loop.vertices.size(), loop.perimeter, hole.vertex_count,
                            hole.face_count);
    } else {
      absl::StrAppendFormat(&summary, "loop %d (%d rim vertices, perimeter %g): left open, %s\n",
                            hole.loop, loop.vertices.size(), loop.perimeter, hole.open_reason);
    }
  }
  absl::StrAppendFormat(&summary,
                        "filled %d of %d boundary loops; vertices %d -> %d, faces %d -> %d\n",
                        filled, (*domain)->holes().size(), mesh->num_vertices(),
                        filled_mesh->num_vertices(), mesh->num_faces(), filled_mesh->num_faces());
  absl::StrAppendFormat(&summary, "wrote %s\n", output_path);
  std::cout << summary;
  return kExitSuccess;
}

}  // namespace geodesic::cli
