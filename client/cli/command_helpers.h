// Pieces the local commands (local_commands.cpp) and the remote ones (remote_commands.cpp) share,
// so that `geodesic compute` and `geodesic --server ADDR compute` take the same flags, reject
// the same mistakes with the same messages and print the same summary lines.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "client/cli/arguments.h"
#include "core/distance_query.h"
#include "core/surface_point.h"

namespace geodesic::cli {

using Clock = std::chrono::steady_clock;

double MillisecondsSince(Clock::time_point start);

// LoadMesh with a progress line on stderr.
absl::StatusOr<TriangleMesh> LoadWithProgress(const std::string& path);
// The file name's extension without the dot, in lower case ("" when there is none).
std::string LowerCaseExtension(const std::string& path);
// InvalidArgument naming --output unless `path` ends in a mesh format the CLI writes.
absl::Status CheckMeshOutputPath(const std::string& path);

// Parses the command line; returns an exit status when the command must stop here (help shown
// or a usage error reported), nothing when it should run.
std::optional<int> ParseOrExit(ArgumentParser& parser, absl::string_view command,
                               std::span<const std::string> args);

// A JSON string literal.
std::string JsonString(absl::string_view text);

// A JSON number with full precision; JSON has no infinity or NaN, so those become null.
std::string JsonNumber(double value);

// "F:b0,b1,b2" -> a face point; whether the face exists is checked against the mesh later.
absl::StatusOr<SurfacePoint> ParseFacePoint(absl::string_view text);

// The flags of `compute` that do not depend on where it runs. Defaults are the documented ones.
struct ComputeFlags {
  std::vector<std::uint64_t> source_vertices;  // --source, in the order given
  std::vector<std::string> face_point_texts;   // --source-point, as typed (for the summary)
  std::vector<SurfacePoint> face_points;       // --source-point, parsed
  std::string method_name;                     // --method (required)
  DistanceOptions options;                     // --lambda, --max-distance; the method once checked
  std::string output_path;                     // --output (required)
  std::string shadow_path;                     // --shadow-output: empty for none
  // --source and --source-point together, in the order given (a matrix's rows).
  std::vector<SurfacePoint> sources_in_order;
  // --target and --target-point, in the order given: the values are at these points only.
  std::vector<SurfacePoint> targets;
};

// `compute` writes a field (or its values at the targets); `matrix` a sources x targets matrix;
// `path` the geodesic path from each target to its nearest source.
enum class ComputeCommand { kCompute, kMatrix, kPath };

// Registers the flags above on `parser`, writing into `flags` (which must outlive parsing);
// `matrix` has no --shadow-output.
void AddComputeFlags(ArgumentParser& parser, ComputeFlags& flags,
                     ComputeCommand command = ComputeCommand::kCompute);

// The checks that need no mesh, in the order they are reported: the method, that there is a
// source, --lambda, --max-distance and the --output format (a field's, or with --target not
// .ply; a matrix's .npy or .csv, and that it has targets; paths' .obj, .csv or .json, and that
// there are targets). Returns the query's options (the
// method from --method), or an InvalidArgument error whose message is the usage error to print.
absl::StatusOr<DistanceOptions> CheckComputeFlags(
    const ComputeFlags& flags, ComputeCommand command = ComputeCommand::kCompute);

// What a finished `matrix` prints to stdout; `time_line` as for compute.
std::string FormatMatrixSummary(const DistanceOptions& options, const std::string& mesh,
                                std::size_t rows, std::size_t columns,
                                std::span<const double> values, const std::string& time_line,
                                const std::string& output_path);

// "N (vertex 3, face point 7:0.2,0.3,0.5, ...)": the sources as typed, the first few listed.
std::string DescribeSources(const std::vector<std::uint64_t>& vertices,
                            const std::vector<std::string>& face_points);

// What a finished `compute` prints to stdout. `time_line` is the one line that differs between
// a local and a remote run (without its newline).
struct ComputeSummary {
  DistanceOptions options;
  std::string mesh;  // the file path or the mesh id
  std::size_t num_vertices = 0;
  std::size_t num_faces = 0;
  std::string time_line;
  std::span<const double> distance;
  std::size_t unreached_count = 0;
  std::size_t shadow_count = 0;
  std::size_t corrected_count = 0;
};
std::string FormatComputeSummary(const ComputeSummary& summary, const ComputeFlags& flags);

}  // namespace geodesic::cli
