#include "common/mesh_info.h"

#include <algorithm>
#include <utility>

namespace geodesic {

MeshInfo MeshInfo::Describe(MeshId id, std::string name, const PreparedMesh& mesh) {
  const MeshAnalysis& analysis = mesh.analysis();
  MeshInfo info;
  info.id = std::move(id);
  info.name = std::move(name);
  info.num_vertices = analysis.num_vertices;
  info.num_faces = analysis.num_faces;
  info.num_edges = analysis.num_edges;
  info.num_isolated_vertices = analysis.num_isolated_vertices;
  info.num_components = analysis.num_components;
  info.euler_characteristic = analysis.euler_characteristic;
  info.genus = analysis.genus;
  info.watertight = analysis.watertight;
  info.orientable = analysis.orientable;
  info.nonorientable_genus = analysis.nonorientable_genus;
  info.num_boundary_loops = analysis.boundary_loops.size();
  // The analysis lists the loops longest first.
  const std::size_t listed = std::min(analysis.boundary_loops.size(), kMaxListedLoops);
  info.boundary_loops.reserve(listed);
  for (std::size_t i = 0; i < listed; ++i) {
    const BoundaryLoop& loop = analysis.boundary_loops[i];
    info.boundary_loops.push_back({loop.vertices.size(), loop.perimeter});
  }
  info.bounding_box = analysis.bounding_box;
  info.mean_edge_length = analysis.mean_edge_length;
  info.total_area = analysis.total_area;
  info.memory_bytes = mesh.memory_bytes();
  return info;
}

}  // namespace geodesic
