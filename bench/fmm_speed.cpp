// Solver speed on every mesh of a folder, closed and with holes punched.
//
//   fmm_speed [--meshes DIR] [--meshes-list A,B] [--holes K] [--radius R] [--seed S]
//             [--grid N] [--markdown OUT] [Google Benchmark flags, e.g. --benchmark_repetitions=5]
//
// Benchmarks, named METHOD/MESH/VARIANT (VARIANT = closed or holed):
//   prepare       PreparedMesh::Create (boundary analysis, stencils, hole models), memory
//   tables        the crossing tables of every hole the default options cross, which the first
//                 open-boundary query that crosses a hole builds (holed variant only), wall
//                 time on one thread per hardware thread (the default)
//   tables_1_thread  the same on one thread
// Everything else is single-threaded and timed in CPU time.
//   dijkstra      a plain binary-heap Dijkstra over the mesh's edges from the same source: the
//                 same amount of queue work per vertex as a march and no triangle updates, the
//                 reference for what a march can cost
//   fmm_virtual   plain FMM, virtual-source update (the default, and the open-boundary reference)
//   fmm_planar    plain FMM, textbook planar update
//   open_total    open-boundary FMM computing its own reference
//   open_reused   open-boundary FMM given a precomputed reference (the correction pass alone)
// The open-boundary benchmarks run with the tables built, as every query after the first does.
// Every solve starts from the vertex SourceFromSeed(seed); the holed variant punches --holes
// holes of radius --radius * sqrt(area) keeping that vertex. --grid N adds a flat N x N grid
// ((N + 1)^2 vertices, alternating diagonals; variant "border": as generated, with its outer
// border, and not holed) marched from its corner vertex 0. After the run, a table gives
// ns/vertex and the ratios open / fmm measured in this same run (the minimum over repetitions when
// --benchmark_repetitions is given).
#include <benchmark/benchmark.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <queue>
#include <string>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_format.h"
#include "bench/bench_common.h"
#include "core/fast_marching.h"
#include "core/hole_punching.h"
#include "core/mesh_io.h"
#include "core/open_boundary_fmm.h"
#include "core/parallel_for.h"
#include "core/prepared_mesh.h"

namespace geodesic::bench {
namespace {

struct Case {
  std::string mesh_name;
  std::string variant;  // "closed" or "holed"
  std::shared_ptr<const PreparedMesh> prepared;
  SurfacePoint source;
  DistanceField reference;
  std::size_t shadow_count = 0;     // the vertices the correction pass re-marches
  std::size_t corrected_count = 0;  // the shadow vertices it lowers below the reference
};

void BM_Prepare(benchmark::State& state, const Case* c) {
  for (auto _ : state) {
    state.PauseTiming();
    TriangleMesh copy = c->prepared->mesh();
    state.ResumeTiming();
    std::shared_ptr<const PreparedMesh> prepared = PreparedMesh::Create(std::move(copy));
    benchmark::DoNotOptimize(prepared.get());
  }
  state.counters["MB"] = static_cast<double>(c->prepared->memory_bytes()) / 1e6;
}

// Wall time (UseRealTime): the build runs on `threads` threads.
void BM_HoleTables(benchmark::State& state, const Case* c, int threads) {
  OpenBoundaryOptions options;
  options.execution.threads = threads;
  for (auto _ : state) {
    const OpenBoundarySolver solver(c->prepared->fast_marching(), c->prepared->analysis());
    if (absl::Status status = solver.BuildHoleTables(options); !status.ok()) {
      state.SkipWithError(std::string(status.message()).c_str());
      break;
    }
    benchmark::DoNotOptimize(&solver);
  }
}

void SetVertexCounters(benchmark::State& state, const Case& c) {
  // Seconds per vertex, printed with an SI prefix (e.g. "350n" = 350 ns per vertex).
  state.counters["per_vertex"] = benchmark::Counter(
      static_cast<double>(c.prepared->mesh().num_vertices()),
      benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

void BM_Fmm(benchmark::State& state, const Case* c, UpdateRule rule) {
  FastMarchingOptions options;
  options.update_rule = rule;
  for (auto _ : state) {
    absl::StatusOr<DistanceField> field =
        c->prepared->fast_marching().Compute({&c->source, 1}, options);
    if (!field.ok()) {
      state.SkipWithError(std::string(field.status().message()).c_str());
      break;
    }
    benchmark::DoNotOptimize(field->distance.data());
  }
  SetVertexCounters(state, *c);
}

// Shortest paths along the edges from `source`, with a binary heap and lazy deletion (std::
// priority_queue): the textbook Dijkstra a march is compared with, allocating its arrays per
// query as a march does.
std::vector<double> EdgeDijkstra(const TriangleMesh& mesh, VertexId source) {
  struct Entry {
    double key;
    VertexId vertex;
    bool operator>(const Entry& other) const { return key > other.key; }
  };
  std::vector<double> distance(mesh.num_vertices(), kInfinity);
  std::vector<std::uint8_t> done(mesh.num_vertices(), 0);
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> queue;
  distance[source] = 0;
  queue.push({0, source});
  while (!queue.empty()) {
    const Entry e = queue.top();
    queue.pop();
    if (done[e.vertex]) continue;
    done[e.vertex] = 1;
    // Each face around v gives the edges from v to its two other corners.
    for (HalfedgeId corner : mesh.vertex_corners(e.vertex)) {
      const FaceId f = TriangleMesh::face_of(corner);
      const int k = static_cast<int>(corner % 3);
      const Triangle& t = mesh.triangle(f);
      const VertexId next = t[(k + 1) % 3], previous = t[(k + 2) % 3];
      const double via_next = e.key + mesh.edge_length(corner);
      const double via_previous = e.key + mesh.edge_length(3 * f + (k + 2) % 3);
      if (via_next < distance[next]) {
        distance[next] = via_next;
        queue.push({via_next, next});
      }
      if (via_previous < distance[previous]) {
        distance[previous] = via_previous;
        queue.push({via_previous, previous});
      }
    }
  }
  return distance;
}

void BM_Dijkstra(benchmark::State& state, const Case* c) {
  const VertexId source = std::get<VertexId>(c->source.location);
  for (auto _ : state) {
    std::vector<double> distance = EdgeDijkstra(c->prepared->mesh(), source);
    benchmark::DoNotOptimize(distance.data());
  }
  SetVertexCounters(state, *c);
}

void BM_OpenTotal(benchmark::State& state, const Case* c) {
  // One thread: the reference, then the correction (with more, Compute runs the reference beside
  // the filled domain's march, which this CPU time of one thread would not count).
  OpenBoundaryOptions options;
  options.execution.threads = 1;
  for (auto _ : state) {
    absl::StatusOr<OpenBoundaryField> field =
        c->prepared->open_boundary().Compute({&c->source, 1}, options);
    if (!field.ok()) {
      state.SkipWithError(std::string(field.status().message()).c_str());
      break;
    }
    benchmark::DoNotOptimize(field->distance.data());
  }
  SetVertexCounters(state, *c);
}

void BM_OpenReused(benchmark::State& state, const Case* c) {
  for (auto _ : state) {
    absl::StatusOr<OpenBoundaryField> field =
        c->prepared->open_boundary().Compute({&c->source, 1}, c->reference);
    if (!field.ok()) {
      state.SkipWithError(std::string(field.status().message()).c_str());
      break;
    }
    benchmark::DoNotOptimize(field->distance.data());
  }
  SetVertexCounters(state, *c);
}

// Console output as usual, plus the measured times of every benchmark kept for the ratio table.
class CollectingReporter : public benchmark::ConsoleReporter {
 public:
  struct Measurement {
    double cpu_ms = NAN;
    double real_ms = NAN;
    bool from_aggregate = false;  // the minimum over repetitions
  };

  CollectingReporter() : ConsoleReporter(isatty(STDOUT_FILENO) ? OO_ColorTabular : OO_Tabular) {}

  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& run : runs) {
      if (run.error_occurred) continue;
      Measurement& m = results_[run.run_name.function_name];
      const Measurement now = {run.GetAdjustedCPUTime() * Scale(run.time_unit),
                               run.GetAdjustedRealTime() * Scale(run.time_unit),
                               run.run_type == Run::RT_Aggregate};
      if (run.run_type == Run::RT_Aggregate) {
        if (run.aggregate_name == "min") m = now;
      } else if (!m.from_aggregate) {
        m = now;
      }
    }
  }

  Measurement Get(const std::string& name) const {
    auto it = results_.find(name);
    return it == results_.end() ? Measurement{} : it->second;
  }

 private:
  static double Scale(benchmark::TimeUnit unit) {
    switch (unit) {
      case benchmark::kNanosecond:
        return 1e-6;
      case benchmark::kMicrosecond:
        return 1e-3;
      case benchmark::kMillisecond:
        return 1;
      case benchmark::kSecond:
        return 1e3;
    }
    return NAN;
  }
  std::map<std::string, Measurement> results_;
};

// Milliseconds, plus the minimum over repetitions: on a shared machine every disturbance makes a
// run slower, never faster, so the fastest repetition is the closest to the solver's own cost.
void Configure(benchmark::internal::Benchmark* b) {
  b->Unit(benchmark::kMillisecond)->ComputeStatistics("min", [](const std::vector<double>& v) {
    return *std::min_element(v.begin(), v.end());
  });
}

// The flat grid AppendFlatGrid makes, as a mesh.
absl::StatusOr<TriangleMesh> FlatGrid(int n) {
  std::vector<Vec3> positions;
  std::vector<Triangle> triangles;
  AppendFlatGrid(n, positions, triangles);
  return TriangleMesh::Create(std::move(positions), std::move(triangles));
}

int Run(int argc, char** argv) {
  std::string mesh_dir = kDefaultMeshDir, markdown_path;
  std::vector<std::string> names;
  int holes = 3;
  int grid = 0;
  double radius = 0.08;
  long long seed = 1;
  // Our flags first; everything else goes to Google Benchmark.
  std::vector<char*> rest = {argv[0]};
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    const bool ours = arg == "--meshes" || arg == "--meshes-list" || arg == "--holes" ||
                      arg == "--radius" || arg == "--seed" || arg == "--markdown" ||
                      arg == "--grid";
    if (!ours) {
      rest.push_back(argv[i]);
      continue;
    }
    if (i + 1 >= argc) {
      std::cerr << "fmm_speed: " << arg << " needs a value\n";
      return 2;
    }
    const std::string value = argv[++i];
    bool ok = true;
    if (arg == "--meshes") mesh_dir = value;
    if (arg == "--meshes-list") names = SplitList(value);
    if (arg == "--markdown") markdown_path = value;
    if (arg == "--holes") ok = absl::SimpleAtoi(value, &holes) && holes >= 1;
    if (arg == "--radius") ok = absl::SimpleAtod(value, &radius) && radius > 0 && radius <= 0.5;
    if (arg == "--grid") ok = absl::SimpleAtoi(value, &grid) && grid >= 1 && grid <= 4000;
    if (arg == "--seed") ok = absl::SimpleAtoi(value, &seed) && seed >= 0;
    if (!ok) {
      std::cerr << "fmm_speed: bad value '" << value << "' for " << arg << "\n";
      return 2;
    }
  }
  int rest_argc = static_cast<int>(rest.size());
  benchmark::Initialize(&rest_argc, rest.data());
  if (benchmark::ReportUnrecognizedArguments(rest_argc, rest.data())) return 2;

  absl::StatusOr<std::vector<MeshFile>> meshes = ListMeshFiles(mesh_dir, names);
  if (!meshes.ok()) {
    std::cerr << "fmm_speed: " << meshes.status().message() << "\n";
    return 1;
  }
  std::vector<std::unique_ptr<Case>> cases;
  auto add_case = [&](const std::string& name, TriangleMesh m, VertexId v,
                      const char* variant) -> absl::Status {
    auto c = std::make_unique<Case>();
    c->mesh_name = name;
    c->variant = variant;
    c->prepared = PreparedMesh::Create(std::move(m));
    c->source = SurfacePoint::AtVertex(v);
    absl::StatusOr<DistanceField> reference = c->prepared->fast_marching().Compute({&c->source, 1});
    if (!reference.ok()) return reference.status();
    c->reference = *std::move(reference);
    if (absl::Status tables = c->prepared->open_boundary().BuildHoleTables(); !tables.ok()) {
      return tables;
    }
    absl::StatusOr<OpenBoundaryField> open =
        c->prepared->open_boundary().Compute({&c->source, 1}, c->reference);
    if (!open.ok()) return open.status();
    c->shadow_count = open->shadow_count;
    c->corrected_count = open->corrected_count;
    cases.push_back(std::move(c));
    return absl::OkStatus();
  };
  for (const MeshFile& file : *meshes) {
    absl::StatusOr<TriangleMesh> mesh = LoadMesh(file.path);
    if (!mesh.ok()) {
      std::cerr << "fmm_speed: " << file.name << ": " << mesh.status().message() << "\n";
      return 1;
    }
    // The holed variant: the first source choice of the seed that the holes can avoid.
    std::optional<PunchedMesh> punched;
    VertexId source = 0;
    std::string error;
    for (int attempt = 0; attempt < 4 && !punched; ++attempt) {
      source = SourceFromSeed(*mesh, static_cast<std::uint64_t>(seed), attempt);
      HolePunchOptions options;
      options.num_holes = holes;
      options.radius_fraction = radius;
      options.seed = static_cast<std::uint64_t>(seed);
      options.keep_vertex = source;
      absl::StatusOr<PunchedMesh> result = PunchHoles(*mesh, options);
      if (result.ok()) {
        punched = *std::move(result);
      } else {
        error = std::string(result.status().message());
      }
    }
    if (!punched) {
      std::cerr << "fmm_speed: " << file.name << ": cannot punch holes: " << error << "\n";
      return 1;
    }
    const VertexId holed_source = *punched->kept_vertex;
    absl::Status status = add_case(file.name, *std::move(mesh), source, "closed");
    if (status.ok()) status = add_case(file.name, std::move(punched->mesh), holed_source, "holed");
    if (!status.ok()) {
      std::cerr << "fmm_speed: " << file.name << ": " << status.message() << "\n";
      return 1;
    }
  }

  if (grid > 0) {
    absl::StatusOr<TriangleMesh> mesh = FlatGrid(grid);
    absl::Status status = mesh.status();
    if (status.ok())
      status = add_case(absl::StrFormat("grid%d", grid), *std::move(mesh), 0, "border");
    if (!status.ok()) {
      std::cerr << "fmm_speed: grid: " << status.message() << "\n";
      return 1;
    }
  }

  for (const auto& c : cases) {
    const std::string suffix = "/" + c->mesh_name + "/" + c->variant;
    const Case* p = c.get();
    benchmark::RegisterBenchmark(("prepare" + suffix).c_str(), BM_Prepare, p)->Apply(Configure);
    if (c->variant == "holed") {
      benchmark::RegisterBenchmark(("tables_1_thread" + suffix).c_str(), BM_HoleTables, p, 1)
          ->Apply(Configure)
          ->UseRealTime();
      benchmark::RegisterBenchmark(("tables" + suffix).c_str(), BM_HoleTables, p, 0)
          ->Apply(Configure)
          ->UseRealTime();
    }
    benchmark::RegisterBenchmark(("dijkstra" + suffix).c_str(), BM_Dijkstra, p)->Apply(Configure);
    benchmark::RegisterBenchmark(("fmm_virtual" + suffix).c_str(), BM_Fmm, p,
                                 UpdateRule::kVirtualSource)
        ->Apply(Configure);
    benchmark::RegisterBenchmark(("fmm_planar" + suffix).c_str(), BM_Fmm, p, UpdateRule::kPlanar)
        ->Apply(Configure);
    benchmark::RegisterBenchmark(("open_total" + suffix).c_str(), BM_OpenTotal, p)
        ->Apply(Configure);
    benchmark::RegisterBenchmark(("open_reused" + suffix).c_str(), BM_OpenReused, p)
        ->Apply(Configure);
  }
  CollectingReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();

  // CPU time, not wall time: on a shared machine the wall time of a single-threaded solve also
  // counts the time other processes held the core. Both are in the JSON output.
  Table table({"mesh",
               "variant",
               "V",
               "prepare ms",
               "tables ms, 1 thread",
               "tables ms",
               "MB",
               "dijkstra ms",
               "fmm ms",
               "fmm ns/vertex",
               "fmm / dijkstra",
               "planar ms",
               "planar ns/vertex",
               "open total ms",
               "open reused ms",
               "open total / fmm",
               "open reused / fmm",
               "shadow %",
               "corrected % of shadow",
               "reused / fmm per shadow vertex",
               "fmm wall ms"});
  std::vector<std::string> verdicts;
  for (const auto& c : cases) {
    const std::string suffix = "/" + c->mesh_name + "/" + c->variant;
    const double vertices = static_cast<double>(c->prepared->mesh().num_vertices());
    const double prepare = reporter.Get("prepare" + suffix).cpu_ms;
    const bool holed = c->variant == "holed";
    const std::string tables_1_thread =
        holed ? Fixed(reporter.Get("tables_1_thread" + suffix).real_ms, 2) : "-";
    const std::string tables = holed ? Fixed(reporter.Get("tables" + suffix).real_ms, 2) : "-";
    const double fmm = reporter.Get("fmm_virtual" + suffix).cpu_ms;
    const double dijkstra = reporter.Get("dijkstra" + suffix).cpu_ms;
    const double fmm_wall = reporter.Get("fmm_virtual" + suffix).real_ms;
    const double planar = reporter.Get("fmm_planar" + suffix).cpu_ms;
    const double total = reporter.Get("open_total" + suffix).cpu_ms;
    const double reused = reporter.Get("open_reused" + suffix).cpu_ms;
    const double shadow = static_cast<double>(c->shadow_count);
    table.AddRow(
        {c->mesh_name,
         c->variant,
         absl::StrFormat("%.0f", vertices),
         Fixed(prepare, 2),
         tables_1_thread,
         tables,
         Fixed(static_cast<double>(c->prepared->memory_bytes()) / 1e6, 1),
         Fixed(dijkstra, 2),
         Fixed(fmm, 2),
         Fixed(fmm * 1e6 / vertices, 0),
         Fixed(fmm / dijkstra, 2),
         Fixed(planar, 2),
         Fixed(planar * 1e6 / vertices, 0),
         Fixed(total, 2),
         Fixed(reused, 3),
         Fixed(total / fmm, 2),
         Fixed(reused / fmm, 2),
         Fixed(100.0 * shadow / vertices, 0),
         shadow > 0 ? Fixed(100.0 * static_cast<double>(c->corrected_count) / shadow, 1) : "-",
         shadow > 0 ? Fixed((reused / shadow) / (fmm / vertices), 2) : "-",
         Fixed(fmm_wall, 2)});
    verdicts.push_back(absl::StrFormat(
        "%s %s: plain FMM / Dijkstra %s (target <= 2: %s), %s ns/vertex (target <= 150: %s)",
        c->mesh_name, c->variant, Fixed(fmm / dijkstra, 2), fmm / dijkstra <= 2 ? "met" : "NOT met",
        Fixed(fmm * 1e6 / vertices, 0), fmm * 1e6 / vertices <= 150 ? "met" : "NOT met"));
    if (c->mesh_name == "bunny" && c->variant == "closed") {
      verdicts.push_back(absl::StrFormat("bunny closed: plain FMM %s ms (target <= 8 ms): %s",
                                         Fixed(fmm, 2), fmm <= 8 ? "met" : "NOT met"));
    }
    if (c->variant == "holed") {
      verdicts.push_back(absl::StrFormat(
          "%s holed: open total / fmm %s (target <= 1.6: %s), open reused / fmm %s (target <= "
          "1.0: %s; issue 3: <= 0.6: %s)",
          c->mesh_name, Fixed(total / fmm, 2), total / fmm <= 1.6 ? "met" : "NOT met",
          Fixed(reused / fmm, 2), reused / fmm <= 1.0 ? "met" : "NOT met",
          reused / fmm <= 0.6 ? "met" : "NOT met"));
    }
  }
  std::cout << "\n";
  table.PrintText(std::cout);
  for (const std::string& v : verdicts) std::cout << v << "\n";
  if (!markdown_path.empty()) {
    std::ofstream md(markdown_path);
    md << absl::StrFormat(
        "Source SourceFromSeed(%d); holed = %d holes of radius %g x sqrt(area) punched with seed "
        "%d. Times are single-threaded CPU time per solve (the minimum over repetitions when "
        "repeated), except the tables: wall time on one thread, and on one thread per hardware "
        "thread (%d here, the default), the table build being the one parallel step; the last "
        "column is the wall time of plain FMM, which includes waiting for "
        "the core on a loaded machine. `shadow %%` is the share of the vertices the correction "
        "pass re-marches, `corrected %% of shadow` the share of those it lowers below plain FMM; "
        "`reused / fmm per shadow vertex` is its time per re-marched vertex over "
        "plain FMM's time per vertex, so that reused / fmm = shadow share x that ratio.\n\n",
        seed, holes, radius, seed, ResolveThreadCount(0));
    table.PrintMarkdown(md);
    md << "\n";
    for (const std::string& v : verdicts) md << "- " << v << "\n";
    if (!md) {
      std::cerr << "fmm_speed: cannot write " << markdown_path << "\n";
      return 1;
    }
  }
  return 0;
}

}  // namespace
}  // namespace geodesic::bench

int main(int argc, char** argv) { return geodesic::bench::Run(argc, argv); }
