// Meshes generated in code for known-answer tests: a flat square grid, an icosphere, an open
// cylinder, a torus, and a helper that cuts faces out of any of them (to make holes).
//
// Every generator returns a valid geodesic::TriangleMesh (it aborts with a message if
// TriangleMesh::Create rejects it, which would be a bug in the generator or the validator).
#pragma once

#include <functional>
#include <vector>

#include "absl/status/statusor.h"
#include "core/triangle_mesh.h"

namespace geodesic::analytic {

// The square [0, size] x [0, size] in the plane z = 0, split into nx x ny cells of two triangles.
// Vertex (i, j), 0 <= i <= nx, 0 <= j <= ny, is at (size * i / nx, size * j / ny, 0) and has index
// j * (nx + 1) + i. The diagonal of cell (i, j) alternates with the parity of i + j, so the mesh
// has no preferred diagonal direction. Requires nx, ny >= 1 and size > 0.
TriangleMesh MakeGrid(int nx, int ny, double size);

// Index of grid vertex (i, j) in MakeGrid(nx, ...).
inline VertexId GridVertex(int nx, int i, int j) { return static_cast<VertexId>(j * (nx + 1) + i); }

// Unit sphere centred at the origin: an icosahedron whose triangles are split into four
// `subdivisions` times, with every vertex projected onto the sphere. Closed, genus 0;
// 10 * 4^s + 2 vertices and 20 * 4^s faces.
TriangleMesh MakeIcosphere(int subdivisions);

// Open cylinder of the given radius around the z axis, from z = 0 to z = height, without caps:
// `around` >= 3 vertices per ring and `along` >= 1 bands of quads (along + 1 rings). Vertex k of
// ring r has index r * around + k and lies at angle 2 pi k / around. Two boundary loops
// (the rings z = 0 and z = height), genus 0.
TriangleMesh MakeOpenCylinder(double radius, double height, int around, int along);

// Torus around the z axis: tube of radius `minor_radius` whose centre circle has radius
// `major_radius`, with major_segments x minor_segments quads (each >= 3). Closed, genus 1.
TriangleMesh MakeTorus(double major_radius, double minor_radius, int major_segments,
                       int minor_segments);

// A mesh with some faces removed, and the vertex correspondence with the mesh it came from.
struct SubMesh {
  TriangleMesh mesh;
  // original_vertex[new vertex] = vertex of the source mesh.
  std::vector<VertexId> original_vertex;
  // new_vertex[source vertex] = vertex of `mesh`, or kInvalidIndex when it was dropped.
  std::vector<VertexId> new_vertex;
};

// Removes every face whose centroid satisfies `remove`, then drops the vertices no remaining face
// references (the others keep their relative order). Fails with TriangleMesh::Create's error when
// the result is invalid, e.g. no face left or a vertex where two fans now only touch.
absl::StatusOr<SubMesh> RemoveFacesWhere(const TriangleMesh& mesh,
                                         const std::function<bool(const Vec3& centroid)>& remove);

}  // namespace geodesic::analytic
