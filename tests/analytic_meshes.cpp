#include "tests/analytic_meshes.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <numbers>
#include <utility>

namespace geodesic::analytic {
namespace {

// Generated meshes are valid by construction; a rejection is a bug worth stopping the test for.
TriangleMesh MustCreate(const char* what, std::vector<Vec3> positions,
                        std::vector<Triangle> triangles) {
  auto mesh = TriangleMesh::Create(std::move(positions), std::move(triangles));
  if (!mesh.ok()) {
    std::fprintf(stderr, "%s: generated mesh rejected: %s\n", what,
                 std::string(mesh.status().message()).c_str());
    std::abort();
  }
  return *std::move(mesh);
}

Vec3 Normalized(const Vec3& v) { return (1.0 / Norm(v)) * v; }

}  // namespace

TriangleMesh MakeGrid(int nx, int ny, double size) {
  std::vector<Vec3> positions;
  positions.reserve(static_cast<std::size_t>((nx + 1) * (ny + 1)));
  for (int j = 0; j <= ny; ++j) {
    for (int i = 0; i <= nx; ++i) {
      positions.push_back({size * i / nx, size * j / ny, 0.0});
    }
  }
  std::vector<Triangle> triangles;
  triangles.reserve(static_cast<std::size_t>(2 * nx * ny));
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      const VertexId a = GridVertex(nx, i, j), b = GridVertex(nx, i + 1, j);
      const VertexId c = GridVertex(nx, i + 1, j + 1), d = GridVertex(nx, i, j + 1);
      if ((i + j) % 2 == 0) {  // diagonal a-c
        triangles.push_back({a, b, c});
        triangles.push_back({a, c, d});
      } else {  // diagonal b-d
        triangles.push_back({a, b, d});
        triangles.push_back({b, c, d});
      }
    }
  }
  return MustCreate("MakeGrid", std::move(positions), std::move(triangles));
}

TriangleMesh MakeIcosphere(int subdivisions) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Vec3> positions = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0},
                                 {0, -1, t}, {0, 1, t}, {0, -1, -t}, {0, 1, -t},
                                 {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  for (Vec3& p : positions) p = Normalized(p);
  std::vector<Triangle> triangles = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                     {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                     {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                     {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (int level = 0; level < subdivisions; ++level) {
    // One midpoint per edge, shared by the edge's two faces.
    std::map<std::pair<VertexId, VertexId>, VertexId> midpoint_of_edge;
    auto midpoint = [&](VertexId a, VertexId b) {
      const auto key = std::minmax(a, b);
      auto [it, inserted] = midpoint_of_edge.try_emplace(key, 0);
      if (inserted) {
        it->second = static_cast<VertexId>(positions.size());
        positions.push_back(Normalized(0.5 * (positions[a] + positions[b])));
      }
      return it->second;
    };
    std::vector<Triangle> finer;
    finer.reserve(4 * triangles.size());
    for (const Triangle& f : triangles) {
      const VertexId ab = midpoint(f[0], f[1]), bc = midpoint(f[1], f[2]),
                     ca = midpoint(f[2], f[0]);
      finer.push_back({f[0], ab, ca});
      finer.push_back({f[1], bc, ab});
      finer.push_back({f[2], ca, bc});
      finer.push_back({ab, bc, ca});
    }
    triangles = std::move(finer);
  }
  return MustCreate("MakeIcosphere", std::move(positions), std::move(triangles));
}

TriangleMesh MakeOpenCylinder(double radius, double height, int around, int along) {
  std::vector<Vec3> positions;
  for (int r = 0; r <= along; ++r) {
    const double z = height * r / along;
    for (int k = 0; k < around; ++k) {
      const double angle = 2.0 * std::numbers::pi * k / around;
      positions.push_back({radius * std::cos(angle), radius * std::sin(angle), z});
    }
  }
  auto index = [around](int r, int k) { return static_cast<VertexId>(r * around + k % around); };
  std::vector<Triangle> triangles;
  for (int r = 0; r < along; ++r) {
    for (int k = 0; k < around; ++k) {
      triangles.push_back({index(r, k), index(r, k + 1), index(r + 1, k + 1)});
      triangles.push_back({index(r, k), index(r + 1, k + 1), index(r + 1, k)});
    }
  }
  return MustCreate("MakeOpenCylinder", std::move(positions), std::move(triangles));
}

TriangleMesh MakeTorus(double major_radius, double minor_radius, int major_segments,
                       int minor_segments) {
  std::vector<Vec3> positions;
  for (int i = 0; i < major_segments; ++i) {
    const double u = 2.0 * std::numbers::pi * i / major_segments;
    for (int j = 0; j < minor_segments; ++j) {
      const double v = 2.0 * std::numbers::pi * j / minor_segments;
      const double ring = major_radius + minor_radius * std::cos(v);
      positions.push_back({ring * std::cos(u), ring * std::sin(u), minor_radius * std::sin(v)});
    }
  }
  auto index = [&](int i, int j) {
    return static_cast<VertexId>((i % major_segments) * minor_segments + j % minor_segments);
  };
  std::vector<Triangle> triangles;
  for (int i = 0; i < major_segments; ++i) {
    for (int j = 0; j < minor_segments; ++j) {
      triangles.push_back({index(i, j), index(i + 1, j), index(i + 1, j + 1)});
      triangles.push_back({index(i, j), index(i + 1, j + 1), index(i, j + 1)});
    }
  }
  return MustCreate("MakeTorus", std::move(positions), std::move(triangles));
}

absl::StatusOr<SubMesh> RemoveFacesWhere(const TriangleMesh& mesh,
                                         const std::function<bool(const Vec3& centroid)>& remove) {
  std::vector<Triangle> kept;
  std::vector<std::uint8_t> referenced(mesh.num_vertices(), 0);
  for (const Triangle& f : mesh.triangles()) {
    const Vec3 centroid =
        (1.0 / 3.0) * (mesh.position(f[0]) + mesh.position(f[1]) + mesh.position(f[2]));
    if (remove(centroid)) continue;
    kept.push_back(f);
    for (VertexId v : f) referenced[v] = 1;
  }
  std::vector<VertexId> original_vertex;
  std::vector<VertexId> new_vertex(mesh.num_vertices(), kInvalidIndex);
  std::vector<Vec3> positions;
  for (VertexId v = 0; v < mesh.num_vertices(); ++v) {
    if (!referenced[v]) continue;
    new_vertex[v] = static_cast<VertexId>(positions.size());
    original_vertex.push_back(v);
    positions.push_back(mesh.position(v));
  }
  for (Triangle& f : kept) {
    for (VertexId& v : f) v = new_vertex[v];
  }
  auto sub = TriangleMesh::Create(std::move(positions), std::move(kept));
  if (!sub.ok()) return sub.status();
  return SubMesh{*std::move(sub), std::move(original_vertex), std::move(new_vertex)};
}

}  // namespace geodesic::analytic
