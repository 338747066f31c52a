#include "client/cli/command_helpers.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "client/cli/commands.h"
#include "client/cli/progress.h"
#include "core/field_io.h"
#include "core/mesh_io.h"
#include "core/path_io.h"

namespace geodesic::cli {

absl::StatusOr<TriangleMesh> LoadWithProgress(const std::string& path) {
  ProgressLine progress(absl::StrCat("loading mesh ", path));
  return LoadMesh(path);
}

std::string LowerCaseExtension(const std::string& path) {
  std::string extension = std::filesystem::path(path).extension().string();
  if (!extension.empty()) extension.erase(0, 1);  // the dot
  return absl::AsciiStrToLower(extension);
}

absl::Status CheckMeshOutputPath(const std::string& path) {
  if (IsSupportedMeshFormat(LowerCaseExtension(path))) return absl::OkStatus();
  return absl::InvalidArgumentError(absl::StrCat("bad value for --output: '", path,
                                                 "' does not end in .obj, .off, .ply or .stl"));
}

double MillisecondsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

std::optional<int> ParseOrExit(ArgumentParser& parser, absl::string_view command,
                               std::span<const std::string> args) {
  absl::StatusOr<ArgumentParser::Outcome> outcome = parser.Parse(args);
  if (!outcome.ok()) return ReportUsageError(command, outcome.status(), parser.UsageLine());
  if (*outcome == ArgumentParser::Outcome::kHelpRequested) return kExitSuccess;
  return std::nullopt;
}

std::string JsonString(absl::string_view text) {
  std::string out = "\"";
  for (const char c : text) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      case '\r':
        out += "\\r";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          absl::StrAppendFormat(&out, "\\u%04x", static_cast<int>(c));
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

std::string JsonNumber(double value) {
  return std::isfinite(value) ? absl::StrFormat("%.17g", value) : "null";
}

absl::StatusOr<SurfacePoint> ParseFacePoint(absl::string_view text) {
  const std::vector<absl::string_view> face_and_weights = absl::StrSplit(text, ':');
  const absl::Status syntax = absl::InvalidArgumentError(absl::StrCat(
      "'", text, "' is not FACE:B0,B1,B2 (a face index and three barycentric coordinates)"));
  if (face_and_weights.size() != 2) return syntax;
  absl::StatusOr<std::uint64_t> face = ParseUint64(face_and_weights[0]);
  const std::vector<absl::string_view> weights = absl::StrSplit(face_and_weights[1], ',');
  if (!face.ok() || weights.size() != 3) return syntax;
  std::array<double, 3> barycentric;
  for (int k = 0; k < 3; ++k) {
    absl::StatusOr<double> w = ParseDouble(weights[k]);
    if (!w.ok()) return syntax;
    barycentric[k] = *w;
  }
  if (*face > kInvalidIndex - 1) {
    return absl::InvalidArgumentError(absl::StrCat("face ", *face, " is out of range"));
  }
  return SurfacePoint::InFace(static_cast<FaceId>(*face), barycentric);
}

namespace {

// A vertex index from the command line; out of range for VertexId is an error here, out of the
// mesh's range later.
absl::StatusOr<SurfacePoint> ParseVertexPoint(absl::string_view text) {
  absl::StatusOr<std::uint64_t> v = ParseUint64(text);
  if (!v.ok()) return v.status();
  if (*v > kInvalidIndex - 1) {
    return absl::InvalidArgumentError(absl::StrCat("vertex ", *v, " is out of range"));
  }
  return SurfacePoint::AtVertex(static_cast<VertexId>(*v));
}

}  // namespace

void AddComputeFlags(ArgumentParser& parser, ComputeFlags& flags, ComputeCommand command) {
  parser.AddFlag(
      "--source", "V", "source vertex index",
      [&flags](absl::string_view text) {
        absl::StatusOr<std::uint64_t> v = ParseUint64(text);
        if (!v.ok()) return v.status();
        flags.source_vertices.push_back(*v);
        // Beyond VertexId: an index no mesh has, reported against the mesh like any other.
        flags.sources_in_order.push_back(SurfacePoint::AtVertex(
            static_cast<VertexId>(std::min<std::uint64_t>(*v, kInvalidIndex))));
        return absl::OkStatus();
      },
      /*required=*/false, /*repeatable=*/true);
  parser.AddFlag(
      "--source-point", "F:b0,b1,b2", "source inside face F with barycentric coordinates b0,b1,b2",
      [&flags](absl::string_view text) {
        absl::StatusOr<SurfacePoint> point = ParseFacePoint(text);
        if (!point.ok()) return point.status();
        flags.face_point_texts.emplace_back(text);
        flags.face_points.push_back(*point);
        flags.sources_in_order.push_back(*point);
        return absl::OkStatus();
      },
      /*required=*/false, /*repeatable=*/true);
  parser.AddFlag(
      "--target", "V",
      command == ComputeCommand::kMatrix ? "target vertex index (a column)"
      : command == ComputeCommand::kPath
          ? "trace the path from this vertex (repeatable: one path per target, in order)"
          : "write the distance at this vertex only (repeatable: one value per target, in order)",
      [&flags](absl::string_view text) {
        absl::StatusOr<SurfacePoint> point = ParseVertexPoint(text);
        if (!point.ok()) return point.status();
        flags.targets.push_back(*point);
        return absl::OkStatus();
      },
      /*required=*/false, /*repeatable=*/true);
  parser.AddFlag(
      "--target-point", "F:b0,b1,b2",
      "target inside face F (its value blends the corners' values with the weights)",
      [&flags](absl::string_view text) {
        absl::StatusOr<SurfacePoint> point = ParseFacePoint(text);
        if (!point.ok()) return point.status();
        flags.targets.push_back(*point);
        return absl::OkStatus();
      },
      /*required=*/false, /*repeatable=*/true);
  parser.AddString("--method", "fmm|open-boundary", "distance method", &flags.method_name,
                   /*required=*/true);
  parser.AddDouble("--lambda", "L",
                   "open-boundary: weight of the reference field in the queue priority, in [0, 1] "
                   "(default 0.5; ignored by fmm)",
                   &flags.options.lambda);
  parser.AddDouble("--max-distance", "D",
                   "stop marching beyond this distance; farther vertices are 'inf' (default: no "
                   "limit)",
                   &flags.options.max_distance);
  if (command == ComputeCommand::kMatrix) {
    parser.AddString("--output", "FILE", "matrix output (.npy or .csv)", &flags.output_path,
                     /*required=*/true);
    return;
  }
  if (command == ComputeCommand::kPath) {
    parser.AddString("--output", "FILE", "paths output (.obj, .csv or .json)", &flags.output_path,
                     /*required=*/true);
    return;
  }
  parser.AddString("--output", "FILE", "distance output (.txt, .csv, .npy or .ply)",
                   &flags.output_path, /*required=*/true);
  parser.AddString("--shadow-output", "FILE", "shadow mask output, one 0/1 per line",
                   &flags.shadow_path);
}

absl::StatusOr<DistanceOptions> CheckComputeFlags(const ComputeFlags& flags,
                                                  ComputeCommand command) {
  DistanceOptions options = flags.options;
  if (flags.method_name == "fmm") {
    options.method = DistanceMethod::kFastMarching;
  } else if (flags.method_name == "open-boundary") {
    options.method = DistanceMethod::kOpenBoundary;
  } else {
    return absl::InvalidArgumentError(absl::StrCat("bad value for --method: '", flags.method_name,
                                                   "' is not 'fmm' or 'open-boundary'"));
  }
  if (flags.source_vertices.empty() && flags.face_points.empty()) {
    return absl::InvalidArgumentError(
        "no source given: use --source V or --source-point F:b0,b1,b2");
  }
  // The core's checks, worded with the flag's name.
  if (!ValidateLambda(options.lambda).ok()) {
    return absl::InvalidArgumentError(
        absl::StrCat("bad value for --lambda: ", options.lambda, " is not in [0, 1]"));
  }
  if (!ValidateMaxDistance(options.max_distance).ok()) {
    return absl::InvalidArgumentError(
        absl::StrCat("bad value for --max-distance: ", options.max_distance, " is not positive"));
  }
  if (command == ComputeCommand::kPath) {
    if (absl::Status s = CheckPathOutputPath(flags.output_path); !s.ok()) {
      return absl::InvalidArgumentError(absl::StrCat("bad value for --output: ", s.message()));
    }
    if (flags.targets.empty()) {
      return absl::InvalidArgumentError(
          "no target given: use --target V or --target-point F:b0,b1,b2 (one path each)");
    }
    return options;
  }
  absl::StatusOr<FieldFormat> format = FieldFormatFromPath(flags.output_path);
  if (!format.ok()) {
    return absl::InvalidArgumentError(
        absl::StrCat("bad value for --output: ", format.status().message()));
  }
  if (command == ComputeCommand::kMatrix) {
    if (*format != FieldFormat::kNpy && *format != FieldFormat::kCsv) {
      return absl::InvalidArgumentError(absl::StrCat("bad value for --output: '", flags.output_path,
                                                     "': a matrix is written as .npy or .csv"));
    }
    if (flags.targets.empty()) {
      return absl::InvalidArgumentError(
          "no target given: use --target V or --target-point F:b0,b1,b2 (the columns)");
    }
  } else if (!flags.targets.empty() && *format == FieldFormat::kPly) {
    return absl::InvalidArgumentError(
        "bad value for --output: a .ply needs a value at every vertex; drop --target or write "
        ".txt, .csv or .npy");
  }
  return options;
}

std::string FormatMatrixSummary(const DistanceOptions& options, const std::string& mesh,
                                std::size_t rows, std::size_t columns,
                                std::span<const double> values, const std::string& time_line,
                                const std::string& output_path) {
  double max_finite = 0;
  std::size_t unreached = 0;
  for (double d : values) {
    if (std::isfinite(d)) {
      max_finite = std::max(max_finite, d);
    } else {
      ++unreached;
    }
  }
  std::string out;
  if (options.method == DistanceMethod::kFastMarching) {
    absl::StrAppend(&out, "method: fmm\n");
  } else {
    absl::StrAppendFormat(&out, "method: open-boundary (lambda %g)\n", options.lambda);
  }
  absl::StrAppendFormat(&out, "mesh: %s\n", mesh);
  absl::StrAppendFormat(&out, "matrix: %d sources x %d targets\n", rows, columns);
  absl::StrAppend(&out, time_line, "\n");
  absl::StrAppendFormat(&out, "max finite distance: %.9g\n", max_finite);
  absl::StrAppendFormat(&out, "unreached: %d\n", unreached);
  absl::StrAppendFormat(&out, "output: %s\n", output_path);
  return out;
}

std::string DescribeSources(const std::vector<std::uint64_t>& vertices,
                            const std::vector<std::string>& face_points) {
  constexpr std::size_t kListed = 8;
  std::vector<std::string> parts;
  for (std::uint64_t v : vertices) parts.push_back(absl::StrCat("vertex ", v));
  for (const std::string& p : face_points) parts.push_back(absl::StrCat("face point ", p));
  const std::size_t total = parts.size();
  if (total > kListed) {
    parts.resize(kListed);
    parts.push_back(absl::StrCat("... ", total - kListed, " more"));
  }
  return absl::StrCat(total, " (", absl::StrJoin(parts, ", "), ")");
}

std::string FormatComputeSummary(const ComputeSummary& s, const ComputeFlags& flags) {
  double max_finite = 0;
  for (double d : s.distance) {
    if (std::isfinite(d)) max_finite = std::max(max_finite, d);
  }
  std::string out;
  if (s.options.method == DistanceMethod::kFastMarching) {
    absl::StrAppend(&out, "method: fmm\n");
  } else {
    absl::StrAppendFormat(&out, "method: open-boundary (lambda %g)\n", s.options.lambda);
  }
  absl::StrAppendFormat(&out, "mesh: %s (%d vertices, %d faces)\n", s.mesh, s.num_vertices,
                        s.num_faces);
  absl::StrAppendFormat(&out, "sources: %s\n",
                        DescribeSources(flags.source_vertices, flags.face_point_texts));
  if (!flags.targets.empty()) {
    absl::StrAppendFormat(&out, "targets: %d (values at the targets only)\n", flags.targets.size());
  }
  absl::StrAppend(&out, s.time_line, "\n");
  absl::StrAppendFormat(&out, "max finite distance: %.9g\n", max_finite);
  absl::StrAppendFormat(&out, "unreached: %d\n", s.unreached_count);
  if (s.options.method == DistanceMethod::kFastMarching) {
    absl::StrAppendFormat(&out, "shadow: %d vertices (boundary shadow of the fmm field)\n",
                          s.shadow_count);
  } else {
    absl::StrAppendFormat(&out, "shadow: %d vertices, corrected: %d\n", s.shadow_count,
                          s.corrected_count);
  }
  absl::StrAppendFormat(&out, "output: %s\n", flags.output_path);
  if (!flags.shadow_path.empty()) {
    absl::StrAppendFormat(&out, "shadow output: %s\n", flags.shadow_path);
  }
  return out;
}

}  // namespace geodesic::cli
