#include "bench/hidden_surface_oracle.h"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

#include "absl/container/flat_hash_set.h"

namespace geodesic::bench {
namespace {

using Kernel = CGAL::Simple_cartesian<double>;
using Point = Kernel::Point_3;
using Triangle3 = Kernel::Triangle_3;
using Primitive = CGAL::AABB_triangle_primitive<Kernel, std::vector<Triangle3>::const_iterator>;
using AabbTree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;

Point ToPoint(const Vec3& v) { return {v.x, v.y, v.z}; }

std::array<VertexId, 3> SortedCorners(VertexId a, VertexId b, VertexId c) {
  std::array<VertexId, 3> corners{a, b, c};
  std::sort(corners.begin(), corners.end());
  return corners;
}

}  // namespace

struct HiddenSurfaceOracle::Tree {
  std::vector<Triangle3> triangles;  // the primitives point into it: filled before the tree
  AabbTree tree;
};

HiddenSurfaceOracle::HiddenSurfaceOracle(const TriangleMesh& closed, const TriangleMesh& punched,
                                         std::span<const VertexId> original_vertex)
    : tree_(std::make_unique<Tree>()) {
  absl::flat_hash_set<std::array<VertexId, 3>> kept;
  for (const Triangle& t : punched.triangles()) {
    kept.insert(SortedCorners(original_vertex[t[0]], original_vertex[t[1]], original_vertex[t[2]]));
  }
  for (const Triangle& t : closed.triangles()) {
    if (kept.contains(SortedCorners(t[0], t[1], t[2]))) continue;
    tree_->triangles.emplace_back(ToPoint(closed.position(t[0])), ToPoint(closed.position(t[1])),
                                  ToPoint(closed.position(t[2])));
  }
  tree_->tree.insert(tree_->triangles.begin(), tree_->triangles.end());
  tree_->tree.build();
  // The distance queries' search tree is built lazily by the first query: build it here, so
  // that Reshape only reads.
  tree_->tree.accelerate_distance_queries();
  if (!tree_->triangles.empty()) tree_->tree.closest_point(Point(0, 0, 0));
}

HiddenSurfaceOracle::~HiddenSurfaceOracle() = default;

double HiddenSurfaceOracle::DistanceTo(const Vec3& p) const {
  if (tree_->triangles.empty()) return std::numeric_limits<double>::infinity();
  return std::sqrt(tree_->tree.squared_distance(ToPoint(p)));
}

void HiddenSurfaceOracle::Reshape(const BoundaryLoop& rim, int smoothing, HoleFill& fill) const {
  if (tree_->triangles.empty()) return;
  const std::size_t rim_size = rim.vertices.size(), n = fill.positions.size();
  std::vector<Vec3> offset(n, Vec3{0, 0, 0});
  for (std::size_t v = rim_size; v < n; ++v) {
    const Point closest = tree_->tree.closest_point(ToPoint(fill.positions[v]));
    offset[v] = Vec3{closest.x(), closest.y(), closest.z()} - fill.positions[v];
  }
  if (smoothing > 0) {
    std::vector<std::vector<std::size_t>> neighbours(n);
    for (const Triangle& t : fill.triangles) {
      for (int k = 0; k < 3; ++k) {
        neighbours[t[k]].push_back(t[(k + 1) % 3]);
        neighbours[t[k]].push_back(t[(k + 2) % 3]);
      }
    }
    std::vector<Vec3> next = offset;
    for (int round = 0; round < smoothing; ++round) {
      for (std::size_t v = rim_size; v < n; ++v) {
        Vec3 sum{0, 0, 0};
        for (std::size_t u : neighbours[v]) sum = sum + offset[u];
        next[v] = (1.0 / static_cast<double>(neighbours[v].size())) * sum;
      }
      std::swap(offset, next);
    }
  }
  for (std::size_t v = rim_size; v < n; ++v) fill.positions[v] = fill.positions[v] + offset[v];
}

}  // namespace geodesic::bench
