// Writing geodesic paths (geodesic_path.h) in the formats the CLI promises, and reading the
// polylines of an .obj back (for drawing them over a field).
#pragma once

#include <span>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/geodesic_path.h"
#include "core/triangle_mesh.h"

namespace geodesic {

// By the extension of `path`:
//   .obj   "v x y z" for every point of every path in order, then one "l i j ..." line per
//          path (1-based, an unreached path or a one-point path has no line: an .obj line needs
//          two points);
//   .csv   header "target,index,x,y,z,face,b0,b1,b2,across_hole", one row per point;
//   .json  {"paths": [{"target", "length", "across_hole_length", "traced_length",
//          "field_value", "source", "unreached", "points": [{"x", "y", "z", "face", "b",
//          "across_hole"}]}]}.
// Coordinates with 17 significant digits. InvalidArgument for another extension.
absl::Status WritePaths(const std::string& path, std::span<const GeodesicPath> paths);

// InvalidArgument naming the extension unless it is .obj, .csv or .json.
absl::Status CheckPathOutputPath(const std::string& path);

// The polylines of an .obj: its "v" lines and, for each "l" line, its points in order
// (negative, relative indices allowed). InvalidArgument naming the line when one is malformed
// or an index is out of range.
absl::StatusOr<std::vector<std::vector<Vec3>>> ReadPolylinesObj(const std::string& path);

}  // namespace geodesic
