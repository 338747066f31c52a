#include "bench/cgal_hole_fill.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/border.h>
#include <CGAL/Polygon_mesh_processing/triangulate_hole.h>
#include <CGAL/Surface_mesh.h>

#include <chrono>
#include <iterator>
#include <utility>
#include <vector>

#include "absl/strings/str_format.h"
#include "core/fast_marching.h"

namespace geodesic::bench {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using CgalMesh = CGAL::Surface_mesh<Kernel::Point_3>;
namespace PMP = CGAL::Polygon_mesh_processing;

}  // namespace

absl::StatusOr<CgalFilledMesh> FillHolesWithCgal(const TriangleMesh& mesh) {
  CgalMesh cgal;
  // Vertices are added in order, so CGAL's vertex index i is our vertex i, and Surface_mesh
  // appends the fills' vertices after them.
  for (const Vec3& p : mesh.positions()) cgal.add_vertex(Kernel::Point_3(p.x, p.y, p.z));
  for (FaceId f = 0; f < mesh.num_faces(); ++f) {
    const Triangle& t = mesh.triangle(f);
    if (cgal.add_face(CgalMesh::Vertex_index(t[0]), CgalMesh::Vertex_index(t[1]),
                      CgalMesh::Vertex_index(t[2])) == CgalMesh::null_face()) {
      return absl::FailedPreconditionError(
          absl::StrFormat("CGAL cannot add face %d (faces not consistently oriented?)", f));
    }
  }
  std::size_t loops_filled = 0, loops_failed = 0;
  std::vector<CgalMesh::Halfedge_index> borders;
  PMP::extract_boundary_cycles(cgal, std::back_inserter(borders));
  const auto start = std::chrono::steady_clock::now();
  for (CgalMesh::Halfedge_index h : borders) {
    std::vector<CgalMesh::Face_index> faces;
    std::vector<CgalMesh::Vertex_index> vertices;
    const auto [success, faces_out, vertices_out] = PMP::triangulate_refine_and_fair_hole(
        cgal, h, std::back_inserter(faces), std::back_inserter(vertices));
    (void)faces_out;
    (void)vertices_out;
    if (success && !faces.empty()) {
      ++loops_filled;
    } else {
      ++loops_failed;
    }
  }
  const double fill_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();

  std::vector<Vec3> positions;
  positions.reserve(cgal.number_of_vertices());
  for (CgalMesh::Vertex_index v : cgal.vertices()) {
    const Kernel::Point_3& p = cgal.point(v);
    positions.push_back({p.x(), p.y(), p.z()});
  }
  std::vector<Triangle> triangles;
  triangles.reserve(cgal.number_of_faces());
  for (CgalMesh::Face_index f : cgal.faces()) {
    Triangle t;
    int k = 0;
    for (CgalMesh::Vertex_index v : CGAL::vertices_around_face(cgal.halfedge(f), cgal)) {
      if (k < 3) t[k] = static_cast<VertexId>(v.idx());
      ++k;
    }
    if (k != 3) return absl::InternalError("CGAL's fill produced a face that is not a triangle");
    triangles.push_back(t);
  }
  absl::StatusOr<TriangleMesh> filled =
      TriangleMesh::Create(std::move(positions), std::move(triangles));
  if (!filled.ok()) {
    return absl::InternalError(
        absl::StrFormat("CGAL's filled mesh is not valid: %s", filled.status().message()));
  }
  return CgalFilledMesh{*std::move(filled), mesh.num_vertices(), loops_filled, loops_failed,
                        fill_ms};
}

absl::StatusOr<std::vector<double>> MarchOnCgalFill(const TriangleMesh& mesh,
                                                    std::span<const SurfacePoint> sources) {
  absl::StatusOr<CgalFilledMesh> filled = FillHolesWithCgal(mesh);
  if (!filled.ok()) return filled.status();
  return MarchOnCgalFill(*filled, sources);
}

absl::StatusOr<std::vector<double>> MarchOnCgalFill(const CgalFilledMesh& filled,
                                                    std::span<const SurfacePoint> sources) {
  absl::StatusOr<DistanceField> field = ComputeFastMarching(filled.mesh, sources);
  if (!field.ok()) return field.status();
  field->distance.resize(filled.original_vertices);  // the fills' vertices dropped
  return std::move(field->distance);
}

}  // namespace geodesic::bench
