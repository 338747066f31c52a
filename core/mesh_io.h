// Reading and writing meshes in OBJ, OFF, PLY and STL.
//
// The readers are strict and never repair or drop faces behind our back: coordinates are read
// in double precision, every polygon of the file reaches TriangleMesh::Create (after
// triangulation) and its validation names the first offending element; malformed, truncated or
// empty input is an error naming the line, element or byte count at fault.
#pragma once

#include <string>
#include <string_view>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/triangle_mesh.h"

namespace geodesic {

// File formats by extension, lower case without the dot: "obj", "off", "ply", "stl".
bool IsSupportedMeshFormat(std::string_view format);

// Loads OBJ, OFF, PLY (ASCII and binary) or STL (ASCII and binary), chosen by the extension.
// Polygons with more than three corners are triangulated (fan from the first corner, which is
// exact for convex planar polygons). STL's unshared corner lists are welded by exact position.
// Errors: NotFound when the file does not exist, InvalidArgument when it cannot be parsed or the
// mesh fails validation (see TriangleMesh::Create).
absl::StatusOr<TriangleMesh> LoadMesh(const std::string& path);

// The same from the bytes of a file, with its format given explicitly.
absl::StatusOr<TriangleMesh> LoadMeshFromBytes(std::string_view bytes, std::string_view format);

// Writes the mesh in the format given by the extension of `path` (obj, off, ply, stl).
// OBJ and OFF hold the shortest decimal that reads back to the same double and PLY is binary
// little-endian float64, so these three reload to the identical mesh (same vertex and face
// order). STL is binary with float32 coordinates (the format allows no other), so reloading it
// rounds positions, drops isolated vertices and numbers vertices by first appearance.
absl::Status WriteMesh(const TriangleMesh& mesh, const std::string& path);

// The bytes WriteMesh writes for a format given explicitly ("obj", "off", "ply", "stl").
absl::StatusOr<std::string> EncodeMesh(const TriangleMesh& mesh, std::string_view format);

}  // namespace geodesic
