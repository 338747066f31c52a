// What the server says about a stored mesh: its id and name, its sizes and its boundary
// analysis. The transport-free form the mesh repository and the store keep; the service converts
// it to geodesic.v1.MeshInfo at the edge (proto/conversions.h).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "common/mesh_id.h"
#include "core/boundary_analysis.h"
#include "core/prepared_mesh.h"

namespace geodesic {

struct MeshInfo {
  // Loops listed per mesh: the info of a triangle soup would otherwise hold a loop per face, in
  // the store's catalogue for as long as the mesh is stored and in every listing of it.
  static constexpr std::size_t kMaxListedLoops = 1024;

  struct Loop {
    std::size_t num_vertices = 0;
    double perimeter = 0;
  };

  MeshId id;
  std::string name;
  std::size_t num_vertices = 0;
  std::size_t num_faces = 0;
  std::size_t num_edges = 0;
  std::size_t num_isolated_vertices = 0;
  std::size_t num_components = 0;
  long long euler_characteristic = 0;
  long long genus = 0;
  bool watertight = false;
  bool orientable = true;
  long long nonorientable_genus = 0;  // meaningful when not orientable
  std::size_t num_boundary_loops = 0;
  std::vector<Loop> boundary_loops;  // the kMaxListedLoops longest, longest perimeter first
  BoundingBox bounding_box;
  double mean_edge_length = 0;
  double total_area = 0;
  std::size_t memory_bytes = 0;  // PreparedMesh::memory_bytes()

  // The summary of a prepared mesh stored under `id` and `name`.
  static MeshInfo Describe(MeshId id, std::string name, const PreparedMesh& mesh);
};

}  // namespace geodesic
