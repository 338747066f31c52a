// Content-derived mesh ids: the same vertex and face arrays always get the same id, so an upload
// of a mesh the server already holds is recognised and stored once.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "core/triangle_mesh.h"

namespace geodesic::service {

// XXH3-128 (libxxhash) over the canonical arrays of the validated mesh, as 32 lower-case hex
// digits. The canonical form is: the vertex count and face count as little-endian uint64, then
// every position as three IEEE-754 doubles, then every triangle as three uint32 indices, all in
// mesh order. A mesh uploaded as raw arrays and the same mesh read from a file get the same id
// whenever the file reader produces the same arrays.
std::string ComputeMeshId(const TriangleMesh& mesh);

// The same id from raw upload arrays (x, y, z per vertex; three indices per face) before
// validation. TriangleMesh::Create keeps its input arrays as they are, so this equals
// ComputeMeshId of the mesh built from them; the server uses it to recognise a re-upload without
// validating the mesh again. `coordinates.size()` and `indices.size()` must be multiples of 3.
std::string ComputeMeshIdOfArrays(std::span<const double> coordinates,
                                  std::span<const std::uint32_t> indices);
// The same from unvalidated Vec3 / Triangle arrays (what a client uploads).
std::string ComputeMeshIdOfArrays(std::span<const Vec3> positions,
                                  std::span<const Triangle> triangles);

// True for 32 lower-case hex digits; lets the server answer a malformed id with a precise error.
bool IsWellFormedMeshId(std::string_view id);

}  // namespace geodesic::service
