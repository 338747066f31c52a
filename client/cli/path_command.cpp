#include "client/cli/path_command.h"

#include <iostream>
#include <memory>
#include <optional>
#include <vector>

#include "absl/strings/str_format.h"
#include "client/cli/arguments.h"
#include "client/cli/command_helpers.h"
#include "client/cli/progress.h"
#include "core/path_io.h"
#include "core/prepared_mesh.h"

namespace geodesic::cli {

const char kPathDescription[] =
    "Traces the geodesic path from each target (in the order given) back to its nearest\n"
    "source along the method's distance field, straightened so it is locally shortest, and\n"
    "writes the paths to FILE:\n"
    "  .obj   'v x y z' lines, then one 'l' line per path (from the target to its source)\n"
    "  .csv   target,index,x,y,z,face,b0,b1,b2,across_hole: one row per point\n"
    "  .json  the same points, with each path's length\n"
    "With open-boundary on a mesh with holes a path may cross a hole on the hole's fill: those\n"
    "points have faces numbered after the mesh's (as 'geodesic fill' writes them) and\n"
    "across_hole 1 (the segment ending there lies on the fill). A target no source reaches\n"
    "has no points, and the summary says why.";

namespace {

constexpr absl::string_view kPath = "geodesic path";

}  // namespace

std::string FormatPathSummary(const DistanceOptions& options, const std::string& mesh,
                              std::span<const GeodesicPath> paths, const std::string& time_line,
                              const std::string& output_path) {
  std::string out =
      absl::StrFormat("method: %s, mesh: %s, %d paths\n",
                      options.method == DistanceMethod::kFastMarching ? "fmm" : "open-boundary",
                      mesh, paths.size());
  for (std::size_t i = 0; i < paths.size(); ++i) {
    const GeodesicPath& path = paths[i];
    if (!path.unreached.empty()) {
      absl::StrAppendFormat(&out, "path %d: no path: %s\n", i, path.unreached);
      continue;
    }
    absl::StrAppendFormat(
        &out,
        "path %d: length %.9g to source %d, across holes %.9g (%.1f %%), %d points, field at "
        "target %.9g\n",
        i, path.length, path.source, path.across_hole_length,
        path.length > 0 ? 100 * path.across_hole_length / path.length : 0.0, path.points.size(),
        path.field_value);
  }
  absl::StrAppendFormat(&out, "%s\nwrote %s\n", time_line, output_path);
  return out;
}

int RunPath(const GlobalOptions&, std::span<const std::string> args) {
  std::string mesh_path;
  ComputeFlags flags;
  ArgumentParser parser(std::string(kPath),
                        "MESH --source V ... [--source-point F:b0,b1,b2 ...]\n"
                        "       --target V ... [--target-point F:b0,b1,b2 ...]\n"
                        "       --method fmm|open-boundary [--lambda L] [--max-distance D] "
                        "--output P.obj|P.csv|P.json",
                        kPathDescription);
  parser.AddPositional("MESH", "mesh file (.obj, .off, .ply or .stl)", &mesh_path);
  AddComputeFlags(parser, flags, ComputeCommand::kPath);
  if (std::optional<int> exit = ParseOrExit(parser, kPath, args)) return *exit;
  absl::StatusOr<DistanceOptions> checked = CheckComputeFlags(flags, ComputeCommand::kPath);
  if (!checked.ok()) return ReportUsageError(kPath, checked.status(), parser.UsageLine());
  const DistanceOptions options = *checked;

  const Clock::time_point start = Clock::now();
  absl::StatusOr<TriangleMesh> loaded = LoadWithProgress(mesh_path);
  if (!loaded.ok()) return ReportFailure(kPath, loaded.status());
  for (std::size_t i = 0; i < flags.sources_in_order.size(); ++i) {
    if (absl::Status s = ValidateSurfacePoint(*loaded, flags.sources_in_order[i]); !s.ok()) {
      return ReportFailure(
          kPath, absl::InvalidArgumentError(absl::StrFormat("source %d: %s", i, s.message())));
    }
  }
  if (absl::Status s = ValidateTargets(*loaded, flags.targets); !s.ok()) {
    return ReportFailure(kPath, s);
  }
  std::shared_ptr<const PreparedMesh> prepared;
  {
    ProgressLine progress("preparing mesh");
    prepared = PreparedMesh::Create(*std::move(loaded));
  }
  const Clock::time_point field_start = Clock::now();
  absl::StatusOr<DistanceAnswer> answer;
  {
    ProgressLine progress("computing the field");
    answer = AnswerDistanceQuery(*prepared, flags.sources_in_order, options);
  }
  if (!answer.ok()) return ReportFailure(kPath, answer.status());
  const double field_ms = MillisecondsSince(field_start);
  const Clock::time_point trace_start = Clock::now();
  absl::StatusOr<std::vector<GeodesicPath>> paths;
  {
    ProgressLine progress(absl::StrFormat("tracing %d paths", flags.targets.size()));
    paths = TraceGeodesicPaths(*prepared, flags.sources_in_order, *answer, flags.targets);
  }
  if (!paths.ok()) return ReportFailure(kPath, paths.status());
  const double trace_ms = MillisecondsSince(trace_start);
  {
    ProgressLine progress(absl::StrCat("writing ", flags.output_path));
    if (absl::Status s = WritePaths(flags.output_path, *paths); !s.ok()) {
      return ReportFailure(kPath, s);
    }
  }
  std::cout << FormatPathSummary(
      options, mesh_path, *paths,
      absl::StrFormat("time: total %.1f ms, field %.1f ms, paths %.1f ms", MillisecondsSince(start),
                      field_ms, trace_ms),
      flags.output_path);
  return kExitSuccess;
}

}  // namespace geodesic::cli
