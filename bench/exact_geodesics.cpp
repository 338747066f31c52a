#include "bench/exact_geodesics.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Surface_mesh_shortest_path.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <limits>
#include <mutex>
#include <system_error>
#include <thread>

#include <unistd.h>

#include "absl/status/status.h"
#include "absl/strings/str_format.h"

#define XXH_INLINE_ALL
#include <xxhash.h>

namespace geodesic::bench {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using CgalMesh = CGAL::Surface_mesh<Kernel::Point_3>;
using ShortestPathTraits = CGAL::Surface_mesh_shortest_path_traits<Kernel, CgalMesh>;
using ShortestPath = CGAL::Surface_mesh_shortest_path<ShortestPathTraits>;

constexpr double kInf = std::numeric_limits<double>::infinity();

// Cache file layout (native endianness; the cache is local to one machine):
//   char magic[8] = "GEOEXAC1", u64 mesh hash, u64 vertex count, u64 source, f64 values[count].
constexpr char kCacheMagic[8] = {'G', 'E', 'O', 'E', 'X', 'A', 'C', '1'};
struct CacheHeader {
  char magic[8];
  std::uint64_t mesh_hash;
  std::uint64_t num_vertices;
  std::uint64_t source;
};

bool IsIsolated(const TriangleMesh& mesh, VertexId v) { return mesh.vertex_corners(v).empty(); }

absl::StatusOr<CgalMesh> BuildCgalMesh(const TriangleMesh& mesh) {
  CgalMesh cgal;
  cgal.reserve(mesh.num_vertices(), mesh.num_edges(), mesh.num_faces());
  // Vertices are added in order, so CGAL's vertex index i is our vertex i.
  for (const Vec3& p : mesh.positions()) cgal.add_vertex(Kernel::Point_3(p.x, p.y, p.z));
  for (FaceId f = 0; f < mesh.num_faces(); ++f) {
    const Triangle& t = mesh.triangle(f);
    const auto face = cgal.add_face(CgalMesh::Vertex_index(t[0]), CgalMesh::Vertex_index(t[1]),
                                    CgalMesh::Vertex_index(t[2]));
    if (face == CgalMesh::null_face()) {
      return absl::FailedPreconditionError(absl::StrFormat(
          "CGAL's halfedge mesh rejects face %u (%u, %u, %u): the faces must be consistently "
          "oriented for exact geodesics",
          f, t[0], t[1], t[2]));
    }
  }
  return cgal;
}

std::vector<double> RunShortestPath(ShortestPath& path, const TriangleMesh& mesh, VertexId source) {
  std::vector<double> distance(mesh.num_vertices(), kInf);
  if (IsIsolated(mesh, source)) {
    // CGAL locates a vertex source through one of its faces; an isolated vertex has none and
    // reaches nothing but itself.
    distance[source] = 0;
    return distance;
  }
  path.remove_all_source_points();
  path.add_source_point(CgalMesh::Vertex_index(source));
  path.build_sequence_tree();
  for (VertexId v = 0; v < mesh.num_vertices(); ++v) {
    if (IsIsolated(mesh, v)) continue;
    const double d = path.shortest_distance_to_source_points(CgalMesh::Vertex_index(v)).first;
    // Negative means unreachable in CGAL's convention.
    distance[v] = d >= 0 ? d : kInf;
  }
  distance[source] = 0;
  return distance;
}

}  // namespace

absl::StatusOr<std::vector<ExactPath>> ComputeExactPaths(const TriangleMesh& mesh, VertexId source,
                                                         std::span<const VertexId> targets) {
  for (VertexId v : targets) {
    if (v >= mesh.num_vertices()) {
      return absl::InvalidArgumentError(absl::StrFormat("target %u out of range", v));
    }
  }
  if (source >= mesh.num_vertices()) {
    return absl::InvalidArgumentError(absl::StrFormat("source %u out of range", source));
  }
  absl::StatusOr<CgalMesh> cgal = BuildCgalMesh(mesh);
  if (!cgal.ok()) return cgal.status();
  std::vector<ExactPath> paths(targets.size());
  if (IsIsolated(mesh, source)) {
    for (std::size_t i = 0; i < targets.size(); ++i) {
      if (targets[i] == source) {
        paths[i].points = {mesh.position(source)};
      } else {
        paths[i].length = kInf;
      }
    }
    return paths;
  }
  ShortestPath shortest(*cgal);
  shortest.add_source_point(CgalMesh::Vertex_index(source));
  shortest.build_sequence_tree();
  for (std::size_t i = 0; i < targets.size(); ++i) {
    const CgalMesh::Vertex_index target(targets[i]);
    const double d = IsIsolated(mesh, targets[i])
                         ? -1
                         : shortest.shortest_distance_to_source_points(target).first;
    if (targets[i] == source) {
      paths[i].points = {mesh.position(source)};
      continue;
    }
    if (!(d >= 0)) {
      paths[i].length = kInf;
      continue;
    }
    std::vector<Kernel::Point_3> points;
    shortest.shortest_path_points_to_source_points(target, std::back_inserter(points));
    paths[i].length = d;
    for (const Kernel::Point_3& p : points) {
      paths[i].points.push_back(
          {CGAL::to_double(p.x()), CGAL::to_double(p.y()), CGAL::to_double(p.z())});
    }
  }
  return paths;
}

namespace {

bool ReadCache(const std::string& path, std::uint64_t hash, std::size_t num_vertices,
               VertexId source, std::vector<double>& out) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  CacheHeader header;
  if (!in.read(reinterpret_cast<char*>(&header), sizeof header)) return false;
  if (std::memcmp(header.magic, kCacheMagic, sizeof kCacheMagic) != 0 || header.mesh_hash != hash ||
      header.num_vertices != num_vertices || header.source != source) {
    return false;
  }
  out.resize(num_vertices);
  if (!in.read(reinterpret_cast<char*>(out.data()),
               static_cast<std::streamsize>(num_vertices * sizeof(double)))) {
    return false;
  }
  // The file must end here: a longer file is not one we wrote.
  return in.peek() == std::ifstream::traits_type::eof();
}

absl::Status WriteCache(const std::string& path, std::uint64_t hash, VertexId source,
                        const std::vector<double>& values) {
  CacheHeader header;
  std::memcpy(header.magic, kCacheMagic, sizeof kCacheMagic);
  header.mesh_hash = hash;
  header.num_vertices = values.size();
  header.source = source;
  // Write to a unique temporary name and rename, so a concurrent reader never sees half a file.
  const std::string temp = absl::StrFormat("%s.tmp%d", path, static_cast<int>(::getpid()));
  {
    std::ofstream out(temp, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(&header), sizeof header);
    out.write(reinterpret_cast<const char*>(values.data()),
              static_cast<std::streamsize>(values.size() * sizeof(double)));
    if (!out) return absl::InternalError(absl::StrFormat("cannot write cache file %s", temp));
  }
  std::error_code ec;
  std::filesystem::rename(temp, path, ec);
  if (ec) {
    return absl::InternalError(
        absl::StrFormat("cannot rename %s to %s: %s", temp, path, ec.message()));
  }
  return absl::OkStatus();
}

}  // namespace

std::uint64_t MeshContentHash(const TriangleMesh& mesh) {
  XXH3_state_t* state = XXH3_createState();
  XXH3_64bits_reset(state);
  const auto positions = mesh.positions();
  const auto triangles = mesh.triangles();
  const std::uint64_t counts[2] = {positions.size(), triangles.size()};
  XXH3_64bits_update(state, counts, sizeof counts);
  XXH3_64bits_update(state, positions.data(), positions.size_bytes());
  XXH3_64bits_update(state, triangles.data(), triangles.size_bytes());
  const std::uint64_t hash = XXH3_64bits_digest(state);
  XXH3_freeState(state);
  return hash;
}

absl::StatusOr<std::vector<double>> ComputeExactGeodesics(const TriangleMesh& mesh,
                                                          VertexId source) {
  if (source >= mesh.num_vertices()) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "source vertex %u is out of range: the mesh has %u vertices", source, mesh.num_vertices()));
  }
  absl::StatusOr<CgalMesh> cgal = BuildCgalMesh(mesh);
  if (!cgal.ok()) return cgal.status();
  ShortestPath path(*cgal);
  return RunShortestPath(path, mesh, source);
}

struct ExactGeodesics::Cgal {
  CgalMesh mesh;
  ShortestPath path;
  explicit Cgal(CgalMesh m) : mesh(std::move(m)), path(mesh) {}
};

ExactGeodesics::ExactGeodesics(const TriangleMesh& mesh, std::string cache_dir)
    : mesh_(mesh), cache_dir_(std::move(cache_dir)), mesh_hash_(MeshContentHash(mesh)) {}

ExactGeodesics::~ExactGeodesics() = default;

std::string ExactGeodesics::CachePath(VertexId source) const {
  if (cache_dir_.empty()) return {};
  return absl::StrFormat("%s/%016x-v%u.exact", cache_dir_, mesh_hash_, source);
}

absl::StatusOr<ExactField> ExactGeodesics::FromVertex(VertexId source) {
  if (source >= mesh_.num_vertices()) {
    return absl::InvalidArgumentError(
        absl::StrFormat("source vertex %u is out of range: the mesh has %u vertices", source,
                        mesh_.num_vertices()));
  }
  ExactField field;
  const std::string cache_path = CachePath(source);
  if (!cache_path.empty() &&
      ReadCache(cache_path, mesh_hash_, mesh_.num_vertices(), source, field.distance)) {
    field.from_cache = true;
    return field;
  }
  if (cgal_ == nullptr) {
    absl::StatusOr<CgalMesh> cgal = BuildCgalMesh(mesh_);
    if (!cgal.ok()) return cgal.status();
    cgal_ = std::make_unique<Cgal>(*std::move(cgal));
  }
  const auto start = std::chrono::steady_clock::now();
  field.distance = RunShortestPath(cgal_->path, mesh_, source);
  field.compute_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (absl::Status s = Store(source, field.distance); !s.ok()) return s;
  return field;
}

absl::Status ExactGeodesics::Store(VertexId source, const std::vector<double>& distance) const {
  if (distance.size() != mesh_.num_vertices() || source >= mesh_.num_vertices()) {
    return absl::InvalidArgumentError(
        absl::StrFormat("exact field for vertex %u has %u values; the mesh has %u vertices", source,
                        distance.size(), mesh_.num_vertices()));
  }
  const std::string cache_path = CachePath(source);
  if (cache_path.empty()) return absl::OkStatus();
  std::error_code ec;
  std::filesystem::create_directories(cache_dir_, ec);
  if (ec) {
    return absl::InternalError(
        absl::StrFormat("cannot create cache directory %s: %s", cache_dir_, ec.message()));
  }
  return WriteCache(cache_path, mesh_hash_, source, distance);
}

absl::Status PrefillExactCache(const TriangleMesh& mesh, const std::string& cache_dir,
                               std::span<const VertexId> sources, int jobs) {
  if (cache_dir.empty()) return absl::InvalidArgumentError("PrefillExactCache needs a cache_dir");
  // Only the sources without a valid cache entry; duplicates once.
  std::vector<VertexId> missing;
  {
    ExactGeodesics probe(mesh, cache_dir);
    const std::uint64_t hash = MeshContentHash(mesh);
    std::vector<double> scratch;
    for (VertexId source : sources) {
      if (source >= mesh.num_vertices()) {
        return absl::InvalidArgumentError(
            absl::StrFormat("source vertex %u is out of range: the mesh has %u vertices", source,
                            mesh.num_vertices()));
      }
      if (std::find(missing.begin(), missing.end(), source) != missing.end()) continue;
      if (!ReadCache(probe.CachePath(source), hash, mesh.num_vertices(), source, scratch)) {
        missing.push_back(source);
      }
    }
  }
  if (missing.empty()) return absl::OkStatus();
  const int threads = std::clamp(jobs, 1, static_cast<int>(missing.size()));
  std::atomic<std::size_t> next{0};
  std::mutex mutex;  // guards first_error and stderr
  absl::Status first_error;
  auto work = [&]() {
    ExactGeodesics exact(mesh, cache_dir);
    for (std::size_t i = next++; i < missing.size(); i = next++) {
      absl::StatusOr<ExactField> field = exact.FromVertex(missing[i]);
      std::lock_guard<std::mutex> lock(mutex);
      if (!field.ok()) {
        if (first_error.ok()) first_error = field.status();
        return;
      }
      std::cerr << absl::StrFormat("  exact distances from vertex %u: %.1f s (%d of %d)\n",
                                   missing[i], field->compute_seconds, i + 1, missing.size());
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
  return first_error;
}

}  // namespace geodesic::bench
