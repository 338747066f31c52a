// The strict readers of core/mesh_io.cpp agree with OpenMesh's readers on well-formed files.
//
// The engine parses meshes itself (OpenMesh's readers hand coordinates over as float, drop faces
// with repeated indices and accept truncated files; see docs/mesh-io.md), so OpenMesh serves here
// as the reference implementation the strict readers are checked against.
#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>

#include <unistd.h>

#include <filesystem>

#include "core/mesh_io.h"
#include "gtest/gtest.h"

namespace geodesic {
namespace {

using OpenMeshTriangles = OpenMesh::TriMesh_ArrayKernelT<>;

void ExpectSameMesh(const std::string& path) {
  SCOPED_TRACE(path);
  absl::StatusOr<TriangleMesh> ours = LoadMesh(path);
  ASSERT_TRUE(ours.ok()) << ours.status();
  OpenMeshTriangles theirs;
  ASSERT_TRUE(OpenMesh::IO::read_mesh(theirs, path));
  ASSERT_EQ(ours->num_vertices(), theirs.n_vertices());
  ASSERT_EQ(ours->num_faces(), theirs.n_faces());
  for (const auto vh : theirs.vertices()) {
    const auto p = theirs.point(vh);
    const Vec3& q = ours->position(static_cast<VertexId>(vh.idx()));
    // OpenMesh stores float coordinates; ours keep the file's double precision.
    const double tolerance = 1e-6 * (1 + std::abs(q.x) + std::abs(q.y) + std::abs(q.z));
    ASSERT_NEAR(p[0], q.x, tolerance);
    ASSERT_NEAR(p[1], q.y, tolerance);
    ASSERT_NEAR(p[2], q.z, tolerance);
  }
  for (const auto fh : theirs.faces()) {
    std::vector<VertexId> corners;
    for (const auto vh : theirs.fv_range(fh)) corners.push_back(static_cast<VertexId>(vh.idx()));
    const Triangle& t = ours->triangle(static_cast<FaceId>(fh.idx()));
    // Same cyclic order; OpenMesh may start the cycle at another corner.
    ASSERT_EQ(corners.size(), 3u);
    const auto start = std::find(corners.begin(), corners.end(), t[0]);
    ASSERT_NE(start, corners.end());
    std::rotate(corners.begin(), start, corners.end());
    EXPECT_EQ(corners, (std::vector<VertexId>{t[0], t[1], t[2]}));
  }
}

TEST(OpenMeshCrossCheckTest, BundledObjFiles) {
  ExpectSameMesh(GEODESIC_DATA_DIR "/max_planck.obj");
  ExpectSameMesh(GEODESIC_DATA_DIR "/bunny.obj");
}

TEST(OpenMeshCrossCheckTest, FilesWrittenByTheEngine) {
  absl::StatusOr<TriangleMesh> mesh = LoadMesh(GEODESIC_DATA_DIR "/max_planck.obj");
  ASSERT_TRUE(mesh.ok());
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    ("openmesh_crosscheck_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  for (const char* ext : {"off", "ply", "obj"}) {
    const std::string path = (dir / (std::string("max_planck.") + ext)).string();
    ASSERT_TRUE(WriteMesh(*mesh, path).ok()) << path;
    ExpectSameMesh(path);
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace geodesic
