#include "core/path_io.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>

#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"
#include "core/file_bytes.h"
#include "core/status_macros.h"

namespace geodesic {
namespace {

std::string Extension(const std::string& path) {
  std::string extension = std::filesystem::path(path).extension().string();
  if (!extension.empty()) extension.erase(0, 1);
  return absl::AsciiStrToLower(extension);
}

// JSON has no infinity: an unreached path's field value is null.
std::string Number(double value) {
  return std::isfinite(value) ? absl::StrFormat("%.17g", value) : "null";
}

std::string Quoted(const std::string& text) {
  std::string out = "\"";
  for (char c : text) {
    if (c == '"' || c == '\\') out += '\\';
    if (static_cast<unsigned char>(c) < 0x20) {
      absl::StrAppendFormat(&out, "\\u%04x", static_cast<int>(c));
      continue;
    }
    out += c;
  }
  return out + "\"";
}

std::string EncodeObj(std::span<const GeodesicPath> paths) {
  std::string out = "# geodesic paths: one polyline per target, from the target to its source\n";
  for (const GeodesicPath& path : paths) {
    for (const PathPoint& p : path.points) {
      absl::StrAppendFormat(&out, "v %.17g %.17g %.17g\n", p.position.x, p.position.y,
                            p.position.z);
    }
  }
  std::size_t first = 1;
  for (const GeodesicPath& path : paths) {
    if (path.points.size() >= 2) {
      out += "l";
      for (std::size_t i = 0; i < path.points.size(); ++i) absl::StrAppend(&out, " ", first + i);
      out += "\n";
    }
    first += path.points.size();
  }
  return out;
}

std::string EncodeCsv(std::span<const GeodesicPath> paths) {
  std::string out = "target,index,x,y,z,face,b0,b1,b2,across_hole\n";
  for (std::size_t t = 0; t < paths.size(); ++t) {
    for (std::size_t i = 0; i < paths[t].points.size(); ++i) {
      const PathPoint& p = paths[t].points[i];
      absl::StrAppendFormat(&out, "%d,%d,%.17g,%.17g,%.17g,%d,%.17g,%.17g,%.17g,%d\n", t, i,
                            p.position.x, p.position.y, p.position.z, p.face, p.barycentric[0],
                            p.barycentric[1], p.barycentric[2], p.across_hole ? 1 : 0);
    }
  }
  return out;
}

std::string EncodeJson(std::span<const GeodesicPath> paths) {
  std::string out = "{\"paths\": [";
  for (std::size_t t = 0; t < paths.size(); ++t) {
    const GeodesicPath& path = paths[t];
    absl::StrAppendFormat(
        &out,
        "%s\n  {\"target\": %d, \"length\": %s, \"across_hole_length\": %s, \"traced_length\": "
        "%s, \"field_value\": %s, \"source\": %d, \"unreached\": %s, \"points\": [",
        t ? "," : "", t, Number(path.length), Number(path.across_hole_length),
        Number(path.traced_length), Number(path.field_value), path.source,
        path.unreached.empty() ? "null" : Quoted(path.unreached));
    for (std::size_t i = 0; i < path.points.size(); ++i) {
      const PathPoint& p = path.points[i];
      absl::StrAppendFormat(
          &out,
          "%s\n    {\"x\": %.17g, \"y\": %.17g, \"z\": %.17g, \"face\": %d, \"b\": [%.17g, %.17g, "
          "%.17g], \"across_hole\": %s}",
          i ? "," : "", p.position.x, p.position.y, p.position.z, p.face, p.barycentric[0],
          p.barycentric[1], p.barycentric[2], p.across_hole ? "true" : "false");
    }
    out += path.points.empty() ? "]}" : "\n  ]}";
  }
  return out + "\n]}\n";
}

}  // namespace

absl::Status CheckPathOutputPath(const std::string& path) {
  const std::string extension = Extension(path);
  if (extension == "obj" || extension == "csv" || extension == "json") return absl::OkStatus();
  return absl::InvalidArgumentError(
      absl::StrCat("'", path, "' does not end in .obj, .csv or .json"));
}

absl::Status WritePaths(const std::string& path, std::span<const GeodesicPath> paths) {
  RETURN_IF_ERROR(CheckPathOutputPath(path));
  const std::string extension = Extension(path);
  if (extension == "obj") return WriteFileBytes(path, EncodeObj(paths));
  if (extension == "csv") return WriteFileBytes(path, EncodeCsv(paths));
  return WriteFileBytes(path, EncodeJson(paths));
}

absl::StatusOr<std::vector<std::vector<Vec3>>> ReadPolylinesObj(const std::string& path) {
  ASSIGN_OR_RETURN(const std::string bytes, ReadFileBytes(path));
  std::vector<Vec3> vertices;
  std::vector<std::vector<Vec3>> lines;
  std::size_t line_number = 0;
  for (absl::string_view line : absl::StrSplit(bytes, '\n')) {
    ++line_number;
    line = absl::StripAsciiWhitespace(line);
    const std::vector<absl::string_view> words =
        absl::StrSplit(line, absl::ByAnyChar(" \t"), absl::SkipEmpty());
    if (words.empty() || words[0] == "#") continue;
    auto bad = [&](absl::string_view why) {
      return absl::InvalidArgumentError(
          absl::StrFormat("%s line %d: %s: '%s'", path, line_number, why, line));
    };
    if (words[0] == "v") {
      Vec3 v;
      if (words.size() < 4 || !absl::SimpleAtod(words[1], &v.x) ||
          !absl::SimpleAtod(words[2], &v.y) || !absl::SimpleAtod(words[3], &v.z) ||
          !std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z)) {
        return bad("a vertex needs three finite coordinates");
      }
      vertices.push_back(v);
    } else if (words[0] == "l") {
      std::vector<Vec3> polyline;
      for (std::size_t i = 1; i < words.size(); ++i) {
        long long index = 0;
        // "l" entries may carry a texture index after a slash; the vertex comes first.
        const absl::string_view vertex = words[i].substr(0, words[i].find('/'));
        if (!absl::SimpleAtoi(vertex, &index) || index == 0) return bad("bad vertex index");
        const long long n = static_cast<long long>(vertices.size());
        const long long resolved = index > 0 ? index - 1 : n + index;
        if (resolved < 0 || resolved >= n) return bad("vertex index out of range");
        polyline.push_back(vertices[static_cast<std::size_t>(resolved)]);
      }
      if (polyline.size() < 2) return bad("a line needs two vertices");
      lines.push_back(std::move(polyline));
    }
  }
  return lines;
}

}  // namespace geodesic
