// The paper's Table 1 on this engine: time, measured RAM and mean error of four ways to get
// distance on a mesh with holes.
//
//   exact  exact polyhedral distance on the holed mesh (CGAL Surface_mesh_shortest_path,
//          bench/exact_geodesics.h; it stands where the paper has VTP),
//   fmm    plain fast marching on the holed mesh,
//   open   open-boundary fast marching on the holed mesh, timed as the paper does it:
//          reference (the plain FMM field) + correction (the rest of the open-boundary solve).
//   fill   the baseline a user assembles: every hole filled with CGAL's refine-and-fair fill
//          (bench/cgal_hole_fill.h), then plain fast marching on the filled mesh, timed as
//          fill + march.
//
// For every mesh and seed the holes are punched with bench_common.h PunchHolesForSeed (fixed
// count and radius, placement and source from the seed), the holed mesh is written to the work
// folder, and each method runs in a child process of its own (this program with --measure),
// which the parent measures with bench/process_memory.h: wall time of the computation, average
// and peak RSS during it, and the RSS before it (the loaded holed mesh). Errors are computed in
// the parent, over the vertices of the holed mesh:
//   E_exact(X) = mean |X - exact(M)| / exact(M), exact distance on the CLOSED mesh M;
//   E_hole(X)  = mean |X - fmm(M)| / fmm(M), plain FMM on the closed mesh (docs/algorithm.md).
// The exact child stores its field in the exact-field cache, where the parent reads it back.
// Run with --help for the options.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <malloc.h>
#include <unistd.h>

#include "absl/strings/numbers.h"
#include "absl/strings/str_format.h"
#include "bench/bench_common.h"
#include "bench/cgal_hole_fill.h"
#include "bench/exact_geodesics.h"
#include "bench/process_memory.h"
#include "core/boundary_analysis.h"
#include "core/error_metrics.h"
#include "core/fast_marching.h"
#include "core/mesh_io.h"
#include "core/open_boundary_fmm.h"
#include "core/surface_point.h"

namespace geodesic::bench {
namespace {

constexpr const char* kUsage = R"(usage: paper_table [options]

  --meshes DIR          folder of closed meshes (default $GEODESIC_MESHES, else ../shared/meshes)
  --meshes-list A,B     only these meshes (file names without extension), in this order
  --seeds N             seeds first-seed .. first-seed + N - 1 (default 3)
  --first-seed S        (default 1)
  --holes K             holes per mesh (default 3)
  --radius R            hole radius as a fraction of sqrt(surface area) (default 0.07)
  --lambda L            open-boundary priority blend (default 0.5)
  --min-seconds T       each child repeats its computation until T seconds have passed (at
                        least once) and reports the median run (default 0.3)
  --sample-us N         RSS sampling interval in microseconds (default 1000)
  --work-dir DIR        where the holed meshes are written (default: a folder in /tmp)
  --cache-dir DIR       cache of exact fields (default: in the build directory)
  --exact-jobs N        threads for exact fields on the CLOSED meshes not cached yet (default 1)
  --csv OUT             every (mesh, seed, method) at full precision
  --markdown OUT        the tables for docs/benchmarks.md

Internal (the measured child): --measure exact|fmm|open|fill --mesh FILE --source V.
)";

enum class Method { kExact, kFmm, kOpen, kFill };
constexpr Method kMethods[] = {Method::kExact, Method::kFmm, Method::kOpen, Method::kFill};

const char* MethodName(Method m) {
  switch (m) {
    case Method::kExact:
      return "exact";
    case Method::kFmm:
      return "fmm";
    case Method::kOpen:
      return "open";
    case Method::kFill:
      return "fill";
  }
  return "?";
}

struct Options {
  std::string mesh_dir = kDefaultMeshDir;
  std::vector<std::string> mesh_names;
  int num_seeds = 3;
  std::uint64_t first_seed = 1;
  int holes = 3;
  double radius = 0.07;
  double lambda = 0.5;
  double min_seconds = 0.3;
  int sample_us = 1000;
  std::string work_dir;
  std::string cache_dir = DefaultExactCacheDir();
  int exact_jobs = 1;
  std::string csv_path;
  std::string markdown_path;
  // The measured child.
  std::string measure;  // method name; empty in the parent
  std::string child_mesh;
  VertexId child_source = 0;
};

absl::StatusOr<Options> ParseOptions(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&]() -> absl::StatusOr<std::string> {
      if (i + 1 >= argc) return absl::InvalidArgumentError(arg + " needs a value");
      return std::string(argv[++i]);
    };
    auto number = [&](double& out, double low, double high) -> absl::Status {
      absl::StatusOr<std::string> v = value();
      if (!v.ok()) return v.status();
      if (!absl::SimpleAtod(*v, &out) || !(out >= low && out <= high)) {
        return absl::InvalidArgumentError(
            absl::StrFormat("%s: '%s' is not a number in [%g, %g]", arg, *v, low, high));
      }
      return absl::OkStatus();
    };
    auto integer = [&](auto& out, double low, double high) -> absl::Status {
      double d = 0;
      if (absl::Status s = number(d, low, high); !s.ok()) return s;
      if (d != std::floor(d)) return absl::InvalidArgumentError(arg + " must be an integer");
      out = static_cast<std::remove_reference_t<decltype(out)>>(d);
      return absl::OkStatus();
    };
    absl::Status status;
    if (arg == "--help" || arg == "-h") {
      std::cout << kUsage;
      std::exit(0);
    } else if (arg == "--seeds") {
      status = integer(o.num_seeds, 1, 1000);
    } else if (arg == "--first-seed") {
      status = integer(o.first_seed, 0, 1e9);
    } else if (arg == "--holes") {
      status = integer(o.holes, 1, 100);
    } else if (arg == "--radius") {
      status = number(o.radius, 1e-6, 0.5);
    } else if (arg == "--lambda") {
      status = number(o.lambda, 0, 1);
    } else if (arg == "--min-seconds") {
      status = number(o.min_seconds, 0, 3600);
    } else if (arg == "--sample-us") {
      status = integer(o.sample_us, 50, 1e6);
    } else if (arg == "--exact-jobs") {
      status = integer(o.exact_jobs, 1, 256);
    } else if (arg == "--source") {
      status = integer(o.child_source, 0, 4e9);
    } else if (arg == "--meshes" || arg == "--meshes-list" || arg == "--work-dir" ||
               arg == "--cache-dir" || arg == "--csv" || arg == "--markdown" ||
               arg == "--measure" || arg == "--mesh") {
      absl::StatusOr<std::string> v = value();
      if (!v.ok()) return v.status();
      if (arg == "--meshes") o.mesh_dir = *v;
      if (arg == "--meshes-list") o.mesh_names = SplitList(*v);
      if (arg == "--work-dir") o.work_dir = *v;
      if (arg == "--cache-dir") o.cache_dir = *v;
      if (arg == "--csv") o.csv_path = *v;
      if (arg == "--markdown") o.markdown_path = *v;
      if (arg == "--measure") o.measure = *v;
      if (arg == "--mesh") o.child_mesh = *v;
    } else {
      status = absl::InvalidArgumentError("unknown argument " + arg);
    }
    if (!status.ok()) return status;
  }
  if (o.work_dir.empty()) {
    o.work_dir = (std::filesystem::temp_directory_path() /
                  absl::StrFormat("paper_table.%d", static_cast<int>(::getpid())))
                     .string();
  }
  return o;
}

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// ------------------------------------------------------------------------- measured child --

// One run of a method, from the loaded holed mesh to its distance field, including the
// method's per-mesh precomputation (CGAL's halfedge mesh and sequence tree; the marching
// stencils; the boundary analysis and hole models), since a one-shot query pays for it.
struct ChildRun {
  double total_seconds = 0;
  double reference_seconds =
      0;  // open: the plain FMM reference, stencils included; fill: CGAL's fill
  double correction_seconds =
      0;  // open: analysis, hole models and the correction pass; fill: the march
  std::vector<double> distance;  // kept only from the last run of the exact method
};

absl::StatusOr<ChildRun> RunOnce(Method method, const TriangleMesh& mesh, VertexId source,
                                 double lambda, bool keep_field) {
  ChildRun run;
  const auto start = std::chrono::steady_clock::now();
  const SurfacePoint s = SurfacePoint::AtVertex(source);
  if (method == Method::kExact) {
    absl::StatusOr<std::vector<double>> field = ComputeExactGeodesics(mesh, source);
    if (!field.ok()) return field.status();
    run.total_seconds = SecondsSince(start);
    if (keep_field) run.distance = *std::move(field);
    return run;
  }
  if (method == Method::kFill) {
    absl::StatusOr<CgalFilledMesh> filled = FillHolesWithCgal(mesh);
    if (!filled.ok()) return filled.status();
    run.reference_seconds = SecondsSince(start);
    const FastMarchingSolver fmm(filled->mesh);
    absl::StatusOr<DistanceField> field = fmm.Compute({&s, 1});
    if (!field.ok()) return field.status();
    run.total_seconds = SecondsSince(start);
    run.correction_seconds = run.total_seconds - run.reference_seconds;
    return run;
  }
  const FastMarchingSolver fmm(mesh);
  absl::StatusOr<DistanceField> reference = fmm.Compute({&s, 1});
  if (!reference.ok()) return reference.status();
  run.reference_seconds = SecondsSince(start);
  if (method == Method::kOpen) {
    const auto correction_start = std::chrono::steady_clock::now();
    const MeshAnalysis analysis = AnalyzeMesh(mesh);
    const OpenBoundarySolver open(fmm, analysis);
    OpenBoundaryOptions options;
    options.lambda = lambda;
    absl::StatusOr<OpenBoundaryField> field = open.Compute({&s, 1}, *reference, options);
    if (!field.ok()) return field.status();
    run.correction_seconds = SecondsSince(correction_start);
  }
  run.total_seconds = SecondsSince(start);
  return run;
}

int RunChild(const Options& o) {
  Method method;
  if (o.measure == "exact") {
    method = Method::kExact;
  } else if (o.measure == "fmm") {
    method = Method::kFmm;
  } else if (o.measure == "open") {
    method = Method::kOpen;
  } else if (o.measure == "fill") {
    method = Method::kFill;
  } else {
    std::cerr << "paper_table: --measure must be exact, fmm, open or fill\n";
    return 2;
  }
  absl::StatusOr<MeasuredWindow> window = MeasuredWindow::FromEnvironment();
  if (!window.ok()) {
    std::cerr << "paper_table: " << window.status().message() << "\n";
    return 2;
  }
  absl::StatusOr<TriangleMesh> mesh = LoadMesh(o.child_mesh);
  if (!mesh.ok()) {
    std::cerr << "paper_table: " << mesh.status().message() << "\n";
    return 1;
  }
  // Heap the loader freed goes back to the system, so the baseline is the live data (the mesh)
  // and the computation cannot hide in memory the loader left behind.
  ::malloc_trim(0);
  if (absl::Status s = window->Begin(); !s.ok()) {
    std::cerr << "paper_table: " << s.message() << "\n";
    return 1;
  }
  // Repeated until min_seconds have passed, so that short computations get enough RSS samples
  // and a stable median; each run frees everything it allocated before the next starts.
  std::vector<double> total, reference, correction;
  std::vector<double> exact_field;
  const auto start = std::chrono::steady_clock::now();
  for (int k = 0; k < 100000; ++k) {
    // Only the exact field is needed afterwards (for the cache); whether this run is the last
    // is known only after it, so every exact run keeps its field and the previous one is
    // dropped first.
    exact_field.clear();
    exact_field.shrink_to_fit();
    absl::StatusOr<ChildRun> run =
        RunOnce(method, *mesh, o.child_source, o.lambda, method == Method::kExact);
    if (!run.ok()) {
      std::cerr << "paper_table: " << MethodName(method) << ": " << run.status().message() << "\n";
      return 1;
    }
    total.push_back(run->total_seconds);
    reference.push_back(run->reference_seconds);
    correction.push_back(run->correction_seconds);
    exact_field = std::move(run->distance);
    if (SecondsSince(start) >= o.min_seconds) break;
  }
  if (absl::Status s = window->End(); !s.ok()) {
    std::cerr << "paper_table: " << s.message() << "\n";
    return 1;
  }
  if (method == Method::kExact) {
    ExactGeodesics cache(*mesh, o.cache_dir);
    if (absl::Status s = cache.Store(o.child_source, exact_field); !s.ok()) {
      std::cerr << "paper_table: " << s.message() << "\n";
      return 1;
    }
  }
  const absl::Status s = window->Report(absl::StrFormat(
      "runs %d\ntotal_seconds %.9g\nreference_seconds %.9g\ncorrection_seconds %.9g\n",
      total.size(), Median(total), Median(reference), Median(correction)));
  return s.ok() ? 0 : 1;
}

// --------------------------------------------------------------------------------- parent --

struct Measurement {
  int runs = 0;
  double total_seconds = NAN, reference_seconds = NAN, correction_seconds = NAN;
  double baseline_mib = NAN, average_mib = NAN, peak_mib = NAN, loading_peak_mib = NAN;
  std::size_t samples = 0;
  bool peak_from_hwm = false;
  double e_exact = NAN, e_hole = NAN;
  std::string error;
};

struct SeedRow {
  std::string mesh;
  std::uint64_t seed = 0;
  VertexId source = 0;  // in the closed mesh
  std::size_t vertices = 0, faces = 0, vertices_holed = 0, faces_holed = 0;
  double e_exact_fmm_closed = NAN;  // plain FMM on the closed mesh, for scale
  std::map<Method, Measurement> methods;
  std::string error;
};

constexpr double kMiB = 1024.0 * 1024.0;

absl::StatusOr<Measurement> ParseReport(const ChildMeasurement& child) {
  Measurement m;
  std::istringstream in(child.report);
  std::string key;
  double value;
  while (in >> key >> value) {
    if (key == "runs") m.runs = static_cast<int>(value);
    if (key == "total_seconds") m.total_seconds = value;
    if (key == "reference_seconds") m.reference_seconds = value;
    if (key == "correction_seconds") m.correction_seconds = value;
  }
  if (m.runs < 1 || std::isnan(m.total_seconds)) {
    return absl::InternalError("incomplete report from the child: " + child.report);
  }
  m.baseline_mib = static_cast<double>(child.baseline_rss_bytes) / kMiB;
  m.average_mib = child.average_rss_bytes / kMiB;
  m.peak_mib = static_cast<double>(child.peak_rss_bytes) / kMiB;
  m.loading_peak_mib = static_cast<double>(child.loading_peak_rss_bytes) / kMiB;
  m.samples = child.samples;
  m.peak_from_hwm = child.peak_from_high_water_mark;
  return m;
}

class PaperTable {
 public:
  explicit PaperTable(Options options) : o_(std::move(options)) {}

  int Run() {
    absl::StatusOr<std::vector<MeshFile>> meshes = ListMeshFiles(o_.mesh_dir, o_.mesh_names);
    if (!meshes.ok() || meshes->empty()) {
      std::cerr << "paper_table: "
                << (meshes.ok() ? "no meshes in " + o_.mesh_dir
                                : std::string(meshes.status().message()))
                << "\n";
      return 1;
    }
    std::error_code ec;
    std::filesystem::create_directories(o_.work_dir, ec);
    if (ec) {
      std::cerr << "paper_table: cannot create " << o_.work_dir << ": " << ec.message() << "\n";
      return 1;
    }
    char self[4096];
    const ssize_t n = ::readlink("/proc/self/exe", self, sizeof self - 1);
    if (n <= 0) {
      std::cerr << "paper_table: cannot find its own executable\n";
      return 1;
    }
    self_ = std::string(self, static_cast<std::size_t>(n));
    std::cout << absl::StrFormat(
        "paper_table: %d meshes x %d seeds (from %d), %d holes of radius %g x sqrt(area), "
        "lambda %g; children repeat for %g s, RSS sampled every %d us\n\n",
        meshes->size(), o_.num_seeds, o_.first_seed, o_.holes, o_.radius, o_.lambda, o_.min_seconds,
        o_.sample_us);
    for (const MeshFile& mesh : *meshes) RunMesh(mesh);
    return Report();
  }

 private:
  void RunMesh(const MeshFile& file) {
    std::cerr << "paper_table: " << file.name << " ..." << std::endl;
    absl::StatusOr<TriangleMesh> loaded = LoadMesh(file.path);
    if (!loaded.ok()) {
      SeedRow row;
      row.mesh = file.name;
      row.error = std::string(loaded.status().message());
      rows_.push_back(std::move(row));
      return;
    }
    const TriangleMesh& mesh = *loaded;
    const FastMarchingSolver closed_fmm(mesh);
    ExactGeodesics closed_exact(mesh, o_.cache_dir);
    if (o_.exact_jobs > 1 && !o_.cache_dir.empty()) {
      std::vector<VertexId> sources;
      for (int k = 0; k < o_.num_seeds; ++k) {
        sources.push_back(SourceFromSeed(mesh, o_.first_seed + static_cast<std::uint64_t>(k)));
      }
      if (absl::Status s = PrefillExactCache(mesh, o_.cache_dir, sources, o_.exact_jobs); !s.ok()) {
        std::cerr << "paper_table: " << s.message() << "\n";
      }
    }
    for (int k = 0; k < o_.num_seeds; ++k) {
      SeedRow row;
      row.mesh = file.name;
      row.seed = o_.first_seed + static_cast<std::uint64_t>(k);
      row.vertices = mesh.num_vertices();
      row.faces = mesh.num_faces();
      if (absl::Status s = RunSeed(file.name, mesh, closed_fmm, closed_exact, row); !s.ok()) {
        row.error = std::string(s.message());
      }
      PrintRow(row);
      rows_.push_back(std::move(row));
    }
  }

  absl::Status RunSeed(const std::string& name, const TriangleMesh& mesh,
                       const FastMarchingSolver& closed_fmm, ExactGeodesics& closed_exact,
                       SeedRow& row) {
    absl::StatusOr<HoledConfiguration> config =
        PunchHolesForSeed(mesh, row.seed, o_.holes, o_.radius);
    if (!config.ok()) return config.status();
    row.source = config->source;
    const std::vector<VertexId>& original_vertex = config->punched.original_vertex;
    const VertexId source = *config->punched.kept_vertex;
    // The children read the holed mesh from a file; PLY holds float64 positions, so the
    // reloaded mesh is this one exactly (same exact-field cache entry).
    const std::string path = absl::StrFormat("%s/%s-seed%d-holes%d-r%g.ply", o_.work_dir, name,
                                             row.seed, o_.holes, o_.radius);
    if (absl::Status s = WriteMesh(config->punched.mesh, path); !s.ok()) return s;
    const TriangleMesh& holed = config->punched.mesh;
    row.vertices_holed = holed.num_vertices();
    row.faces_holed = holed.num_faces();

    // Ground truths on the closed mesh.
    const SurfacePoint closed_source = SurfacePoint::AtVertex(row.source);
    absl::StatusOr<DistanceField> closed = closed_fmm.Compute({&closed_source, 1});
    if (!closed.ok()) return closed.status();
    absl::StatusOr<ExactField> exact = closed_exact.FromVertex(row.source);
    if (!exact.ok()) return exact.status();
    if (!exact->from_cache) {
      std::cerr << absl::StrFormat("  exact distances on the closed mesh from vertex %u: %.1f s\n",
                                   row.source, exact->compute_seconds);
    }
    row.e_exact_fmm_closed = MeanRelativeError(closed->distance, exact->distance).mean;

    for (Method method : kMethods) {
      Measurement& m = row.methods[method];
      const std::vector<std::string> argv = {self_,
                                             "--measure",
                                             MethodName(method),
                                             "--mesh",
                                             path,
                                             "--source",
                                             absl::StrFormat("%u", source),
                                             "--lambda",
                                             absl::StrFormat("%.17g", o_.lambda),
                                             "--min-seconds",
                                             absl::StrFormat("%.17g", o_.min_seconds),
                                             "--cache-dir",
                                             o_.cache_dir};
      ChildMeasureOptions measure;
      measure.sample_interval = std::chrono::microseconds(o_.sample_us);
      absl::StatusOr<ChildMeasurement> child = RunMeasuredChild(argv, measure);
      absl::StatusOr<Measurement> parsed =
          child.ok() ? ParseReport(*child) : absl::StatusOr<Measurement>(child.status());
      if (!parsed.ok()) {
        m.error = std::string(parsed.status().message());
        continue;
      }
      m = *std::move(parsed);
      // The field of this method, for its errors (computed here, outside any measurement).
      absl::StatusOr<std::vector<double>> field = Field(method, holed, source);
      if (!field.ok()) {
        m.error = std::string(field.status().message());
        continue;
      }
      m.e_exact = MeanRelativeError(*field, exact->distance, original_vertex).mean;
      m.e_hole = MeanRelativeError(*field, closed->distance, original_vertex).mean;
    }
    return absl::OkStatus();
  }

  absl::StatusOr<std::vector<double>> Field(Method method, const TriangleMesh& holed,
                                            VertexId source) const {
    if (method == Method::kExact) {
      // Written by the exact child (or an earlier run).
      ExactGeodesics exact(holed, o_.cache_dir);
      absl::StatusOr<ExactField> field = exact.FromVertex(source);
      if (!field.ok()) return field.status();
      return std::move(field->distance);
    }
    const SurfacePoint s = SurfacePoint::AtVertex(source);
    if (method == Method::kFill) return MarchOnCgalFill(holed, {&s, 1});
    const FastMarchingSolver fmm(holed);
    absl::StatusOr<DistanceField> reference = fmm.Compute({&s, 1});
    if (!reference.ok()) return reference.status();
    if (method == Method::kFmm) return std::move(reference->distance);
    const MeshAnalysis analysis = AnalyzeMesh(holed);
    const OpenBoundarySolver open(fmm, analysis);
    OpenBoundaryOptions options;
    options.lambda = o_.lambda;
    absl::StatusOr<OpenBoundaryField> field = open.Compute({&s, 1}, *reference, options);
    if (!field.ok()) return field.status();
    return std::move(field->distance);
  }

  static std::string Ms(double seconds) {
    if (std::isnan(seconds)) return "-";
    const double ms = 1000 * seconds;
    return ms >= 100 ? Fixed(ms, 0) : ms >= 10 ? Fixed(ms, 1) : Fixed(ms, 2);
  }
  static std::string Ram(const Measurement& m) {
    return Fixed(m.average_mib, 1) + " / " + Fixed(m.peak_mib, 1);
  }
  // Open-boundary (reference + correction) and the fill baseline (fill + march) in two parts.
  static std::string Time(Method method, const Measurement& m) {
    if (method != Method::kOpen && method != Method::kFill) return Ms(m.total_seconds);
    return Ms(m.reference_seconds) + " + " + Ms(m.correction_seconds);
  }

  void PrintRow(const SeedRow& r) const {
    if (!r.error.empty()) {
      std::cout << absl::StrFormat("%s seed %d: error: %s\n", r.mesh, r.seed, r.error);
      return;
    }
    std::cout << absl::StrFormat("%s seed %d (source %u, V' %u, F' %u):\n", r.mesh, r.seed,
                                 r.source, r.vertices_holed, r.faces_holed);
    for (const auto& [method, m] : r.methods) {
      if (!m.error.empty()) {
        std::cout << absl::StrFormat("  %-5s error: %s\n", MethodName(method), m.error);
        continue;
      }
      std::cout << absl::StrFormat(
          "  %-5s %s ms (%d runs)  RSS baseline %.1f, avg %.1f, peak %.1f MiB (%u samples)  "
          "E_exact %s %%  E_hole %s %%\n",
          MethodName(method), Time(method, m), m.runs, m.baseline_mib, m.average_mib, m.peak_mib,
          m.samples, PercentSignificant(m.e_exact), PercentSignificant(m.e_hole));
    }
    std::cout << std::flush;
  }

  // Per mesh: the mean over its seeds of every number (only seeds where all three methods ran).
  struct MeshSummary {
    std::string mesh;
    std::size_t vertices = 0, faces = 0, seeds = 0;
    double vertices_holed = 0, faces_holed = 0, e_exact_fmm_closed = 0;
    std::map<Method, Measurement> methods;
  };

  std::vector<MeshSummary> Summaries() const {
    std::vector<MeshSummary> out;
    for (const SeedRow& r : rows_) {
      if (out.empty() || out.back().mesh != r.mesh) {
        out.push_back({});
        out.back().mesh = r.mesh;
        out.back().vertices = r.vertices;
        out.back().faces = r.faces;
        for (Method method : kMethods) {
          Measurement& m = out.back().methods[method];
          m.total_seconds = m.reference_seconds = m.correction_seconds = 0;
          m.baseline_mib = m.average_mib = m.peak_mib = m.loading_peak_mib = 0;
          m.e_exact = m.e_hole = 0;
          m.peak_from_hwm = true;
        }
      }
      bool complete = r.error.empty();
      for (const auto& [method, m] : r.methods) complete = complete && m.error.empty();
      if (!complete) continue;
      MeshSummary& s = out.back();
      ++s.seeds;
      s.vertices_holed += static_cast<double>(r.vertices_holed);
      s.faces_holed += static_cast<double>(r.faces_holed);
      s.e_exact_fmm_closed += r.e_exact_fmm_closed;
      for (const auto& [method, m] : r.methods) {
        Measurement& sum = s.methods[method];
        sum.runs += m.runs;
        sum.samples += m.samples;
        sum.peak_from_hwm = sum.peak_from_hwm && m.peak_from_hwm;
        sum.total_seconds += m.total_seconds;
        sum.reference_seconds += m.reference_seconds;
        sum.correction_seconds += m.correction_seconds;
        sum.baseline_mib += m.baseline_mib;
        sum.average_mib += m.average_mib;
        sum.peak_mib += m.peak_mib;
        sum.loading_peak_mib += m.loading_peak_mib;
        sum.e_exact += m.e_exact;
        sum.e_hole += m.e_hole;
      }
    }
    for (MeshSummary& s : out) {
      const double k = s.seeds > 0 ? static_cast<double>(s.seeds) : NAN;
      s.vertices_holed /= k;
      s.faces_holed /= k;
      s.e_exact_fmm_closed /= k;
      for (auto& [method, m] : s.methods) {
        for (double* v :
             {&m.total_seconds, &m.reference_seconds, &m.correction_seconds, &m.baseline_mib,
              &m.average_mib, &m.peak_mib, &m.loading_peak_mib, &m.e_exact, &m.e_hole}) {
          *v /= k;
        }
      }
    }
    return out;
  }

  Table MainTable(const std::vector<MeshSummary>& summaries) const {
    Table table({"mesh", "V / F", "V' / F' (holed)", "exact ms", "exact RAM MiB", "exact E_exact %",
                 "fmm ms", "fmm RAM MiB", "fmm E_exact %", "open ms (ref + corr)", "open RAM MiB",
                 "open E_exact %", "CGAL fill + fmm ms (fill + march)", "fill RAM MiB",
                 "fill E_exact %"});
    for (const MeshSummary& s : summaries) {
      const Measurement& e = s.methods.at(Method::kExact);
      const Measurement& f = s.methods.at(Method::kFmm);
      const Measurement& b = s.methods.at(Method::kOpen);
      const Measurement& c = s.methods.at(Method::kFill);
      table.AddRow({s.mesh, absl::StrFormat("%u / %u", s.vertices, s.faces),
                    absl::StrFormat("%.0f / %.0f", s.vertices_holed, s.faces_holed),
                    Ms(e.total_seconds), Ram(e), PercentSignificant(e.e_exact), Ms(f.total_seconds),
                    Ram(f), PercentSignificant(f.e_exact), Time(Method::kOpen, b), Ram(b),
                    PercentSignificant(b.e_exact), Time(Method::kFill, c), Ram(c),
                    PercentSignificant(c.e_exact)});
    }
    return table;
  }

  Table DetailTable(const std::vector<MeshSummary>& summaries) const {
    Table table({"mesh", "seeds", "baseline RSS MiB (exact / fmm / open / fill)",
                 "peak while loading MiB (exact / fmm / open / fill)",
                 "runs per child (exact / fmm / open / fill)", "E_exact fmm(M) %", "E_hole exact %",
                 "E_hole fmm %", "E_hole open %", "E_hole fill %"});
    for (const MeshSummary& s : summaries) {
      const Measurement& e = s.methods.at(Method::kExact);
      const Measurement& f = s.methods.at(Method::kFmm);
      const Measurement& b = s.methods.at(Method::kOpen);
      const Measurement& c = s.methods.at(Method::kFill);
      const double k = static_cast<double>(std::max<std::size_t>(s.seeds, 1));
      table.AddRow({s.mesh, absl::StrFormat("%u", s.seeds),
                    absl::StrFormat("%.1f / %.1f / %.1f / %.1f", e.baseline_mib, f.baseline_mib,
                                    b.baseline_mib, c.baseline_mib),
                    absl::StrFormat("%.1f / %.1f / %.1f / %.1f", e.loading_peak_mib,
                                    f.loading_peak_mib, b.loading_peak_mib, c.loading_peak_mib),
                    absl::StrFormat("%.0f / %.0f / %.0f / %.0f", e.runs / k, f.runs / k, b.runs / k,
                                    c.runs / k),
                    PercentSignificant(s.e_exact_fmm_closed), PercentSignificant(e.e_hole),
                    PercentSignificant(f.e_hole), PercentSignificant(b.e_hole),
                    PercentSignificant(c.e_hole)});
    }
    return table;
  }

  Table SeedTable() const {
    Table table({"mesh", "seed", "src", "V'", "method", "ms", "runs", "baseline MiB", "avg MiB",
                 "peak MiB", "samples", "E_exact %", "E_hole %"});
    for (const SeedRow& r : rows_) {
      if (!r.error.empty()) {
        table.AddRow({r.mesh, absl::StrFormat("%d", r.seed), "-", "-", "-", "error: " + r.error});
        continue;
      }
      for (const auto& [method, m] : r.methods) {
        std::vector<std::string> cells = {
            r.mesh, absl::StrFormat("%d", r.seed), absl::StrFormat("%u", r.source),
            absl::StrFormat("%u", r.vertices_holed), MethodName(method)};
        if (!m.error.empty()) {
          cells.push_back("error: " + m.error);
        } else {
          cells.insert(cells.end(), {Time(method, m), absl::StrFormat("%d", m.runs),
                                     Fixed(m.baseline_mib, 1), Fixed(m.average_mib, 1),
                                     Fixed(m.peak_mib, 1), absl::StrFormat("%u", m.samples),
                                     PercentSignificant(m.e_exact), PercentSignificant(m.e_hole)});
        }
        table.AddRow(std::move(cells));
      }
    }
    return table;
  }

  bool WriteCsv() const {
    std::ofstream out(o_.csv_path);
    out << "mesh,seed,source,vertices,faces,vertices_holed,faces_holed,method,runs,"
           "total_seconds,reference_seconds,correction_seconds,baseline_rss_mib,"
           "average_rss_mib,peak_rss_mib,peak_from_hwm,loading_peak_rss_mib,samples,e_exact,"
           "e_hole,e_exact_fmm_closed,error\n";
    for (const SeedRow& r : rows_) {
      for (Method method : kMethods) {
        auto it = r.methods.find(method);
        const Measurement m = it == r.methods.end() ? Measurement{} : it->second;
        std::string error = !r.error.empty() ? r.error : m.error;
        std::replace(error.begin(), error.end(), ',', ';');
        std::replace(error.begin(), error.end(), '\n', ' ');
        out << absl::StrFormat(
            "%s,%d,%u,%u,%u,%u,%u,%s,%d,%.9g,%.9g,%.9g,%.6g,%.6g,%.6g,%d,%.6g,%u,%.9g,%.9g,%.9g,"
            "%s\n",
            r.mesh, r.seed, r.source, r.vertices, r.faces, r.vertices_holed, r.faces_holed,
            MethodName(method), m.runs, m.total_seconds, m.reference_seconds, m.correction_seconds,
            m.baseline_mib, m.average_mib, m.peak_mib, m.peak_from_hwm ? 1 : 0, m.loading_peak_mib,
            m.samples, m.e_exact, m.e_hole, r.e_exact_fmm_closed, error);
      }
    }
    return static_cast<bool>(out);
  }

  int Report() const {
    const std::vector<MeshSummary> summaries = Summaries();
    std::cout << "\nTable 1 (means over the seeds)\n";
    MainTable(summaries).PrintText(std::cout);
    std::cout << "\n";
    DetailTable(summaries).PrintText(std::cout);
    int status = 0;
    if (!o_.csv_path.empty() && !WriteCsv()) {
      std::cerr << "paper_table: cannot write " << o_.csv_path << "\n";
      status = 1;
    }
    if (!o_.markdown_path.empty()) {
      std::ofstream md(o_.markdown_path);
      bool all_hwm = true;
      for (const SeedRow& r : rows_) {
        for (const auto& [method, m] : r.methods) all_hwm = all_hwm && m.peak_from_hwm;
      }
      md << absl::StrFormat(
          "Setting: %d holes of geodesic radius %g x sqrt(surface area) per mesh, placed by "
          "PunchHolesForSeed for seeds %d-%d (bench/bench_common.h: the source of each seed "
          "is kept clear of the holes); lambda %g. Every number is the mean over the %d seeds.\n\n",
          o_.holes, o_.radius, o_.first_seed, o_.first_seed + o_.num_seeds - 1, o_.lambda,
          o_.num_seeds);
      MainTable(summaries).PrintMarkdown(md);
      md << "\n"
         << absl::StrFormat(
                "Each (mesh, seed, method) ran in a child process of its own that loaded only "
                "the holed mesh (PLY). **ms**: wall time of one computation from the loaded mesh "
                "to the distance field, precomputation included (CGAL's halfedge mesh and "
                "sequence tree; the marching stencils; for open, the boundary analysis and hole "
                "models are in the correction; for fill, CGAL's halfedge mesh and its fills, then "
                "the march on the filled mesh); each child repeats it until %g s have passed and "
                "the median run counts; mesh loading is not timed. **RAM avg / peak**: RSS of "
                "the whole child process (code, libraries, the loaded mesh and what the "
                "computation allocates) during the repeated computation: the mean of samples of "
                "/proc/PID/statm taken by the parent every %d us, and the peak as %s. The RSS "
                "before the computation (the baseline: the process with the loaded mesh, after "
                "malloc_trim returned the loader's freed heap) is in the next table; the "
                "computation's own share is the difference.\n\n",
                o_.min_seconds, o_.sample_us,
                all_hwm ? "VmHWM, reset through /proc/PID/clear_refs when the computation "
                          "started"
                        : "the largest sample (the kernel refused the VmHWM reset)");
      DetailTable(summaries).PrintMarkdown(md);
      md << "\n<details><summary>Every seed</summary>\n\n";
      SeedTable().PrintMarkdown(md);
      md << "\n</details>\n";
      if (!md) {
        std::cerr << "paper_table: cannot write " << o_.markdown_path << "\n";
        status = 1;
      }
    }
    for (const SeedRow& r : rows_) {
      if (!r.error.empty()) status = 1;
      for (const auto& [method, m] : r.methods) {
        if (!m.error.empty()) status = 1;
      }
    }
    return status;
  }

  Options o_;
  std::string self_;
  std::vector<SeedRow> rows_;
};

}  // namespace
}  // namespace geodesic::bench

int main(int argc, char** argv) {
  absl::StatusOr<geodesic::bench::Options> options = geodesic::bench::ParseOptions(argc, argv);
  if (!options.ok()) {
    std::cerr << "paper_table: " << options.status().message() << "\n\n" << geodesic::bench::kUsage;
    return 2;
  }
  if (!options->measure.empty()) return geodesic::bench::RunChild(*options);
  return geodesic::bench::PaperTable(*std::move(options)).Run();
}
