// Properties every mesh accepted by TriangleMesh::Create must have, checked by the fuzz targets.
// A violated property aborts the process (libFuzzer then saves the input as a crash).
#pragma once

#include <cstdio>
#include <cstdlib>
#include <string_view>

#include "core/triangle_mesh.h"

namespace geodesic::fuzz {

// Aborts with `what` when `condition` is false. Unlike assert, never compiled out.
inline void Require(bool condition, std::string_view what) {
  if (condition) return;
  std::fprintf(stderr, "fuzz invariant violated: %.*s\n", static_cast<int>(what.size()),
               what.data());
  std::abort();
}

// Indices in range, no repeated corner, finite positions, half-edge and corner tables that agree
// with the triangles, positive finite edge lengths.
void RequireValidMesh(const TriangleMesh& mesh);

// Same vertex positions (bitwise equal doubles up to the sign of zero) and the same triangles in
// the same order.
bool SameMesh(const TriangleMesh& a, const TriangleMesh& b);

// Encodes the mesh as OBJ, OFF and PLY (lossless) and, when its coordinates are float32 values
// and every vertex is used, as STL; each must load back to the same mesh.
void RequireRoundTrips(const TriangleMesh& mesh);

}  // namespace geodesic::fuzz
