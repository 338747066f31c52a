// Hole-aware distance at scale (docs/benchmarks.md, "Holes at scale").
//
// Builds a wavy 1000 x 1000 grid (1M vertices, z = 0.05 sin(2 pi x) cos(2 pi y) on the unit
// square) with 10 holes: nine round ones of 10-60 cells' radius and one long winding slot, so
// their rims have about 200 to 5000 vertices. Then, in one run:
//   - plain FMM from each of three sources (best of --repeats each): a corner, the middle and
//     the opposite corner;
//   - the first open-boundary query on a freshly prepared mesh, from the first source: the
//     reference FMM, the filled domain's build and the march across it;
//   - later queries from the two other sources (the reference computed beside the march, on two
//     threads: AnswerWithNewReference), best of --repeats each; and the march alone with a
//     reused reference;
//   - the bytes of the filled domain against those of the mesh.
// Prints the times and each one's ratio to plain FMM from the same source (plain FMM from the
// middle costs about 20 % more than from the first corner, from the opposite corner about 40 %
// more), and the first query's CPU time (all threads) against plain FMM's.
//
//   hole_scale [--cells N] [--repeats R] [--lambda L] [--calibrated-fills]
//
// --calibrated-fills: the fills lengthened by their calibration (FilledDomainOptions::calibrate,
// off by default), to tell the calibration's share of the first query.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <numbers>
#include <string>
#include <vector>

#include "core/boundary_analysis.h"
#include "core/prepared_mesh.h"

namespace geodesic {
namespace {

using Clock = std::chrono::steady_clock;
double Ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}
// The process's CPU time, all threads, in ms: on a machine shared with other work a thread may
// wait for a core, and the wall time then counts the wait; the CPU time counts the work.
double CpuMs() { return 1000.0 * static_cast<double>(std::clock()) / CLOCKS_PER_SEC; }

// Whether a face centroid (x, y) falls in one of the holes.
bool InHole(double x, double y) {
  constexpr double kRound[9][3] = {{0.12, 0.12, 0.010}, {0.30, 0.15, 0.015}, {0.50, 0.12, 0.020},
                                   {0.75, 0.15, 0.025}, {0.15, 0.40, 0.030}, {0.45, 0.40, 0.040},
                                   {0.82, 0.42, 0.045}, {0.25, 0.82, 0.050}, {0.70, 0.80, 0.060}};
  for (const auto& h : kRound) {
    if (std::hypot(x - h[0], y - h[1]) < h[2]) return true;
  }
  // The slot: a band 0.006 wide along y = 0.6 + 0.12 sin(8 pi x) for x in [0.08, 0.92].
  return x > 0.08 && x < 0.92 &&
         std::abs(y - (0.6 + 0.12 * std::sin(8 * std::numbers::pi * x))) < 0.003;
}

absl::StatusOr<TriangleMesh> MakeHoledSurface(int cells) {
  const int side = cells + 1;
  std::vector<Vec3> positions;
  positions.reserve(static_cast<std::size_t>(side) * side);
  for (int j = 0; j < side; ++j) {
    for (int i = 0; i < side; ++i) {
      const double x = static_cast<double>(i) / cells, y = static_cast<double>(j) / cells;
      positions.push_back(
          {x, y, 0.05 * std::sin(2 * std::numbers::pi * x) * std::cos(2 * std::numbers::pi * y)});
    }
  }
  std::vector<Triangle> triangles;
  std::vector<std::uint8_t> used(positions.size(), 0);
  auto vertex = [&](int i, int j) { return static_cast<VertexId>(j * side + i); };
  for (int j = 0; j < cells; ++j) {
    for (int i = 0; i < cells; ++i) {
      const double cx = (i + 0.5) / cells, cy = (j + 0.5) / cells;
      if (InHole(cx, cy)) continue;
      const VertexId a = vertex(i, j), b = vertex(i + 1, j), c = vertex(i + 1, j + 1),
                     d = vertex(i, j + 1);
      if ((i + j) % 2 == 0) {
        triangles.push_back({a, b, c});
        triangles.push_back({a, c, d});
      } else {
        triangles.push_back({a, b, d});
        triangles.push_back({b, c, d});
      }
    }
  }
  // Drop the vertices the holes removed entirely.
  for (const Triangle& t : triangles) {
    for (VertexId v : t) used[v] = 1;
  }
  std::vector<VertexId> renumber(positions.size(), kInvalidIndex);
  std::vector<Vec3> kept;
  for (std::size_t v = 0; v < positions.size(); ++v) {
    if (used[v]) {
      renumber[v] = static_cast<VertexId>(kept.size());
      kept.push_back(positions[v]);
    }
  }
  for (Triangle& t : triangles) {
    for (VertexId& v : t) v = renumber[v];
  }
  return TriangleMesh::Create(std::move(kept), std::move(triangles));
}

int Run(int cells, int repeats, double lambda, const FilledDomainOptions& domain_options) {
  absl::StatusOr<TriangleMesh> built = MakeHoledSurface(cells);
  if (!built.ok()) {
    std::fprintf(stderr, "hole_scale: %s\n", std::string(built.status().message()).c_str());
    return 1;
  }
  const TriangleMesh mesh = *std::move(built);
  const MeshAnalysis analysis = AnalyzeMesh(mesh);
  std::printf("mesh: %zu vertices, %zu faces, %zu boundary loops; rim vertices:",
              mesh.num_vertices(), mesh.num_faces(), analysis.boundary_loops.size());
  for (const BoundaryLoop& loop : analysis.boundary_loops)
    std::printf(" %zu", loop.vertices.size());
  std::printf(" (4000: the outer border)\n");

  const std::vector<VertexId> sources = {VertexId{17},
                                         static_cast<VertexId>(mesh.num_vertices() / 2),
                                         static_cast<VertexId>(mesh.num_vertices() - 40)};
  // Plain FMM from each source, best of `repeats`: what each query from that source is
  // compared with.
  std::vector<double> fmm_ms(sources.size(), 1e30), fmm_cpu_ms(sources.size(), 1e30);
  {
    auto prepared = PreparedMesh::Create(mesh);
    for (int r = 0; r < repeats; ++r) {
      for (std::size_t i = 0; i < sources.size(); ++i) {
        const SurfacePoint s = SurfacePoint::AtVertex(sources[i]);
        const auto t0 = Clock::now();
        const double c0 = CpuMs();
        absl::StatusOr<DistanceField> field = prepared->fast_marching().Compute({&s, 1});
        fmm_ms[i] = std::min(fmm_ms[i], Ms(t0, Clock::now()));
        fmm_cpu_ms[i] = std::min(fmm_cpu_ms[i], CpuMs() - c0);
        if (!field.ok()) return 1;
      }
    }
  }

  auto prepared = PreparedMesh::Create(mesh, domain_options);
  const std::size_t before_bytes = prepared->memory_bytes();
  const SurfacePoint first = SurfacePoint::AtVertex(sources[0]);
  DistanceQuery query;
  query.sources = {&first, 1};
  query.lambda = lambda;
  auto t0 = Clock::now();
  const double c0 = CpuMs();
  absl::StatusOr<DistanceResult> result = prepared->Compute(query);
  const double first_ms = Ms(t0, Clock::now());
  const double first_cpu_ms = CpuMs() - c0;
  if (!result.ok()) return 1;
  const FilledDomain* domain = prepared->open_boundary().filled_domain();
  std::size_t filled = 0, fill_vertices = 0;
  if (domain != nullptr) {
    for (const DomainHole& h : domain->holes()) {
      filled += h.filled;
      fill_vertices += h.vertex_count;
      if (!h.filled) {
        std::printf("left open: loop of %zu rim vertices, %s\n",
                    analysis.boundary_loops[h.loop].vertices.size(), h.open_reason.c_str());
      }
    }
  }

  // Later queries from the other sources, best of `repeats` each.
  std::vector<double> later_ms(sources.size(), 1e30), pass_ms(sources.size(), 1e30);
  for (int r = 0; r < repeats; ++r) {
    for (std::size_t i = 1; i < sources.size(); ++i) {
      const SurfacePoint s = SurfacePoint::AtVertex(sources[i]);
      DistanceQuery later;
      later.sources = {&s, 1};
      later.lambda = lambda;
      t0 = Clock::now();
      if (!prepared->Compute(later).ok()) return 1;
      later_ms[i] = std::min(later_ms[i], Ms(t0, Clock::now()));
      absl::StatusOr<DistanceField> reference = prepared->fast_marching().Compute({&s, 1});
      if (!reference.ok()) return 1;
      t0 = Clock::now();
      OpenBoundaryOptions pass_options;
      pass_options.lambda = lambda;
      if (!prepared->open_boundary().Compute({&s, 1}, *reference, pass_options).ok()) return 1;
      pass_ms[i] = std::min(pass_ms[i], Ms(t0, Clock::now()));
    }
  }
  std::printf("filled %zu holes with %zu vertices in all\n", filled, fill_vertices);
  std::printf("plain FMM from vertex %u / %u / %u (best of %d each): %.0f / %.0f / %.0f ms\n",
              sources[0], sources[1], sources[2], repeats, fmm_ms[0], fmm_ms[1], fmm_ms[2]);
  std::printf("first open-boundary query (domain built), from %u:  %8.0f ms  %.2f x FMM\n",
              sources[0], first_ms, first_ms / fmm_ms[0]);
  std::printf("  its CPU time, all threads:                     %8.0f ms  %.2f x FMM's (%.0f ms)\n",
              first_cpu_ms, first_cpu_ms / fmm_cpu_ms[0], fmm_cpu_ms[0]);
  for (std::size_t i = 1; i < sources.size(); ++i) {
    std::printf("later query from %u (reference beside march):  %8.0f ms  %.2f x FMM\n", sources[i],
                later_ms[i], later_ms[i] / fmm_ms[i]);
    std::printf("  reference reused (march only):                 %8.0f ms  %.2f x FMM\n",
                pass_ms[i], pass_ms[i] / fmm_ms[i]);
  }
  const std::size_t domain_bytes = domain != nullptr ? domain->memory_bytes() : 0;
  std::printf(
      "filled domain: %.1f MB against the mesh's %.1f MB (%.2f x); prepared mesh %.1f MB "
      "before the first query (the domain counted at its estimate), %.1f MB after\n",
      domain_bytes / 1e6, mesh.memory_bytes() / 1e6,
      static_cast<double>(domain_bytes) / static_cast<double>(mesh.memory_bytes()),
      before_bytes / 1e6, prepared->memory_bytes() / 1e6);
  return 0;
}

}  // namespace
}  // namespace geodesic

int main(int argc, char** argv) {
  int cells = 1000, repeats = 3;
  double lambda = geodesic::OpenBoundaryOptions{}.lambda;
  geodesic::FilledDomainOptions domain_options;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--calibrated-fills") {
      domain_options.calibrate = true;
    } else if (arg == "--lambda" && i + 1 < argc) {
      lambda = std::atof(argv[++i]);
    } else if ((arg == "--cells" || arg == "--repeats") && i + 1 < argc) {
      (arg == "--cells" ? cells : repeats) = std::atoi(argv[++i]);
    } else {
      std::fprintf(
          stderr,
          "usage: hole_scale [--cells N] [--repeats R] [--lambda L] [--calibrated-fills]\n");
      return 2;
    }
  }
  if (cells < 100 || repeats < 1 || !(lambda >= 0 && lambda <= 1)) {
    std::fprintf(stderr,
                 "hole_scale: --cells must be >= 100, --repeats >= 1 and --lambda in [0, 1]\n");
    return 2;
  }
  return geodesic::Run(cells, repeats, lambda, domain_options);
}
