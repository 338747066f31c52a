// Exact polyhedral geodesic distance, the ground truth of the accuracy benchmarks (E_exact).
//
// Wraps CGAL's Surface_mesh_shortest_path (Xin-Wang / MMP-style window propagation, exact on the
// piecewise-flat surface up to floating-point round-off) with the Epick kernel. CGAL is a
// benchmark-only dependency: nothing in core/ or server/ includes this header.
//
// CGAL takes seconds to minutes per source on 50K-vertex meshes, so fields are cached on disk,
// keyed by a hash of the mesh content (positions and triangles, so the same geometry read from
// any file or format hits the same entry) and the source vertex.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/triangle_mesh.h"

namespace geodesic::bench {

// 64-bit XXH3 hash of the vertex positions and triangles (in order, bit exact).
std::uint64_t MeshContentHash(const TriangleMesh& mesh);

struct ExactField {
  // Per vertex, in mesh units: exact polyhedral distance to the source; +inf where unreachable
  // (another component, an isolated vertex). CGAL reports those as negative values.
  std::vector<double> distance;
  bool from_cache = false;
  double compute_seconds = 0;  // CGAL time when computed now; 0 when read from the cache
};

// Computes exact distances from one vertex, without any cache. InvalidArgument when the source
// is out of range; FailedPrecondition when CGAL's halfedge mesh rejects a face (the faces of
// `mesh` must be consistently oriented).
absl::StatusOr<std::vector<double>> ComputeExactGeodesics(const TriangleMesh& mesh,
                                                          VertexId source);

// The exact shortest paths (CGAL's, through the sequence tree of its window propagation) from
// each target back to the source, as points from the target to the source (the first the
// target's position, the last the source's; the points between on edges or at saddle
// vertices), with their lengths. An unreachable target gets no points and length +inf.
// InvalidArgument when a vertex is out of range; FailedPrecondition as ComputeExactGeodesics.
struct ExactPath {
  std::vector<Vec3> points;
  double length = 0;  // CGAL's exact distance of the target
};
absl::StatusOr<std::vector<ExactPath>> ComputeExactPaths(const TriangleMesh& mesh, VertexId source,
                                                         std::span<const VertexId> targets);

// Exact distances on one mesh from many sources, building the CGAL mesh once (lazily, on the
// first cache miss) and caching every field under `cache_dir` (created when missing; empty
// disables caching). Not thread-safe; use one instance per thread.
class ExactGeodesics {
 public:
  // `mesh` must outlive this object.
  ExactGeodesics(const TriangleMesh& mesh, std::string cache_dir);
  ~ExactGeodesics();

  absl::StatusOr<ExactField> FromVertex(VertexId source);

  // Caches a field computed elsewhere (ComputeExactGeodesics for `source` on this mesh, e.g. in a
  // measured child process), so FromVertex reads it instead of recomputing. Does nothing when
  // caching is disabled; InvalidArgument when the field does not have one value per vertex.
  absl::Status Store(VertexId source, const std::vector<double>& distance) const;

  // Where the field for `source` is (or would be) cached; empty when caching is disabled.
  std::string CachePath(VertexId source) const;

 private:
  struct Cgal;  // the CGAL mesh and its shortest-path structure
  const TriangleMesh& mesh_;
  std::string cache_dir_;
  std::uint64_t mesh_hash_;
  std::unique_ptr<Cgal> cgal_;
};

// Computes and caches the fields of `sources` that are not cached yet, on `jobs` threads (each
// with its own CGAL structure; CGAL's memory grows with the mesh, about 1 KB per vertex).
// Progress goes to stderr. Requires a non-empty cache_dir. Returns the first error.
absl::Status PrefillExactCache(const TriangleMesh& mesh, const std::string& cache_dir,
                               std::span<const VertexId> sources, int jobs);

}  // namespace geodesic::bench
