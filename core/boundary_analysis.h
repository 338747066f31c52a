// Boundary analysis: the open boundaries (holes) of a mesh and the global facts users ask for.
#pragma once

#include <cstddef>
#include <vector>

#include "core/triangle_mesh.h"

namespace geodesic {

struct BoundaryLoop {
  // The loop's vertices in order; consecutive vertices (and the last with the first) share a
  // boundary edge. A vertex appears once.
  std::vector<VertexId> vertices;
  double perimeter = 0;  // sum of the loop's edge lengths, in mesh units
};

struct BoundingBox {
  Vec3 min, max;
  double diagonal() const { return Distance(min, max); }
};

struct MeshAnalysis {
  std::size_t num_vertices = 0;
  std::size_t num_faces = 0;
  std::size_t num_edges = 0;
  std::size_t num_isolated_vertices = 0;  // referenced by no face
  std::size_t num_components = 0;  // connected components of faces (isolated vertices excluded)
  // Euler characteristic V - E + F over referenced vertices.
  long long euler_characteristic = 0;
  // Whether the faces can be oriented consistently (every interior edge traversed in opposite
  // directions by its two faces, after flipping whole faces): false for a Moebius strip or a
  // Klein bottle. Listing faces with mixed orientations does not make a surface non-orientable.
  bool orientable = true;
  // Summed over the orientable components: their genus g from chi = 2 - 2g - loops.
  long long genus = 0;
  // Summed over the non-orientable components: their number of cross-caps k from
  // chi = 2 - k - loops (1 for a Moebius strip, 2 for a Klein bottle). 0 when orientable.
  long long nonorientable_genus = 0;
  // No boundary edges and orientable: a closed surface that can bound a volume.
  bool watertight = false;
  std::vector<BoundaryLoop> boundary_loops;  // longest perimeter first
  BoundingBox bounding_box;
  double mean_edge_length = 0;
  double total_area = 0;
  // Per vertex: index of its boundary loop in boundary_loops, or -1 when not on a boundary.
  std::vector<int> boundary_loop_of_vertex;
};

MeshAnalysis AnalyzeMesh(const TriangleMesh& mesh);

// The rim's turning at each vertex of a boundary loop (its angle sum minus pi), and their total:
// 2 pi minus the total is the Gaussian curvature of the missing patch. A loop whose total lies
// outside [pi / 2, 4 pi - pi / 2] does not bound a disk-like hole (the two rims of a cut through
// a tube turn by about 0 each).
std::vector<double> RimTurningAngles(const TriangleMesh& mesh, const std::vector<VertexId>& rim);
bool BoundsDiskLikeHole(double total_turning);

}  // namespace geodesic
