// Accuracy and speed of geodesic paths (core/geodesic_path.h) against exact polyhedral distance.
//
//   path_accuracy [--meshes DIR] [--meshes-list A,B] [--pairs N (8)] [--cache-dir DIR]
//                 [--exact-jobs N] [--holes K (3)] [--radius R (0.08)] [--speed-mesh NAME (lucy)]
//                 [--cached-only] [--markdown OUT]
//
// On every closed mesh of the folder, N source/target pairs: the source is SourceFromSeed(seed)
// for seeds 1..N (the vertices the other accuracy programs use, so their exact fields are
// shared through the cache), the target SourceFromSeed(seed + kTargetSalt). The plain FMM
// field is marched once per pair and its path traced three ways: the descent alone, the funnel
// in the descent's strip, and the funnel with re-routing round vertices (the default). Each
// length is divided by the exact distance (CGAL, one single-source field per pair). Targets:
// every length >= exact - 1e-9 relative; the default's median <= 1.005, worst <= 1.02.
//
// The same pairs on holed copies of the meshes (K holes of radius R x sqrt(area) punched from
// the seed, PunchHolesForSeed): the paths of plain FMM (around the holes) and of the
// hole-aware open-boundary field (across them), against exact distance on the closed mesh.
//
// --cached-only measures only the pairs whose exact field is cached already (the tables say how
// many), for a quick run on a busy machine; the speed rows need no exact field.
//
// Speed: on the speed mesh, the time to trace and straighten one path against the time of the
// march that made its field (each the fastest of 3 runs); target ratio <= 0.1.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_format.h"
#include "bench/bench_common.h"
#include "bench/exact_geodesics.h"
#include "core/distance_query.h"
#include "core/geodesic_path.h"
#include "core/mesh_io.h"
#include "core/prepared_mesh.h"

namespace geodesic::bench {
namespace {

constexpr const char* kUsage =
    "usage: path_accuracy [--meshes DIR] [--meshes-list A,B] [--pairs N (default 8)]\n"
    "                     [--cache-dir DIR] [--exact-jobs N] [--holes K (default 3)]\n"
    "                     [--radius R (default 0.08)] [--speed-mesh NAME (default lucy)]\n"
    "                     [--cached-only] [--markdown OUT]\n";

constexpr std::uint64_t kTargetSalt = 0x7A26E7ull;
constexpr double kMedianTarget = 1.005, kWorstTarget = 1.02, kSpeedTarget = 0.1;

double Milliseconds(std::chrono::steady_clock::duration d) {
  return std::chrono::duration<double, std::milli>(d).count();
}

// The fastest of `runs` runs of f, in ms, and f's last result.
template <typename F>
auto Fastest(int runs, const F& f, double& ms) {
  ms = kInfinity;
  auto result = f();
  for (int i = 0; i < runs; ++i) {
    const auto start = std::chrono::steady_clock::now();
    result = f();
    ms = std::min(ms, Milliseconds(std::chrono::steady_clock::now() - start));
  }
  return result;
}

VertexId TargetForSeed(const TriangleMesh& mesh, std::uint64_t seed, VertexId source) {
  for (int attempt = 0;; ++attempt) {
    const VertexId t = SourceFromSeed(mesh, seed + kTargetSalt, attempt);
    if (t != source) return t;
  }
}

// Points off their face (coordinates invalid there, or a position they do not give).
std::size_t PointsOffFaces(const TriangleMesh& mesh, const GeodesicPath& path, double scale) {
  std::size_t off = 0;
  for (const PathPoint& p : path.points) {
    if (p.face >= mesh.num_faces()) {
      off += !p.across_hole;  // a fill point must belong to a crossing
      continue;
    }
    const SurfacePoint s = SurfacePoint::InFace(p.face, p.barycentric);
    off += !ValidateSurfacePoint(mesh, s).ok() ||
           Distance(PositionOf(mesh, s), p.position) > 1e-9 * scale;
  }
  return off;
}

struct Variants {
  GeodesicPathOptions traced, funnel, rerouted;
  // The stages alone: the descent, then the funnel; the default adds the re-routing and the
  // retrace of paths longer than the field's value.
  Variants() {
    traced.straighten = false;
    traced.retrace_long_paths = false;
    funnel.straightening.max_reroutes = 0;
    funnel.retrace_long_paths = false;
  }
};

absl::StatusOr<GeodesicPath> OnePath(const PreparedMesh& mesh, VertexId source,
                                     const DistanceAnswer& answer, VertexId target,
                                     const GeodesicPathOptions& options) {
  const SurfacePoint s = SurfacePoint::AtVertex(source), t = SurfacePoint::AtVertex(target);
  absl::StatusOr<std::vector<GeodesicPath>> paths =
      TraceGeodesicPaths(mesh, std::span(&s, 1), answer, std::span(&t, 1), options);
  if (!paths.ok()) return paths.status();
  return std::move(paths->front());
}

struct ClosedStats {
  std::vector<double> traced, funnel, rerouted;  // length / exact
  std::vector<double> field_gap, field_error;    // |L - F| / exact, |F - exact| / exact
  std::vector<double> march_ms, path_ms;
  std::size_t below_exact = 0, off_faces = 0, points = 0;
};

std::string Ratio(double r) { return Fixed(r, 4); }
double Worst(const std::vector<double>& v) {
  return v.empty() ? NAN : *std::max_element(v.begin(), v.end());
}
double Least(const std::vector<double>& v) {
  return v.empty() ? NAN : *std::min_element(v.begin(), v.end());
}
void Append(std::vector<double>& to, const std::vector<double>& from) {
  to.insert(to.end(), from.begin(), from.end());
}

int Run(int argc, char** argv) {
  std::string mesh_dir = kDefaultMeshDir, cache_dir = DefaultExactCacheDir(), markdown_path,
              speed_mesh = "lucy";
  std::vector<std::string> names;
  int pairs = 8, jobs = 1, holes = 3;
  double radius = 0.08;
  bool cached_only = false;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--help" || arg == "-h") {
      std::cout << kUsage;
      return 0;
    }
    if (arg == "--cached-only") {
      cached_only = true;
      continue;
    }
    if (i + 1 >= argc) {
      std::cerr << "path_accuracy: " << arg << ": unknown argument or missing value\n" << kUsage;
      return 2;
    }
    const std::string value = argv[++i];
    bool ok = true;
    if (arg == "--meshes") {
      mesh_dir = value;
    } else if (arg == "--meshes-list") {
      names = SplitList(value);
    } else if (arg == "--pairs") {
      ok = absl::SimpleAtoi(value, &pairs) && pairs >= 1;
    } else if (arg == "--cache-dir") {
      cache_dir = value;
    } else if (arg == "--exact-jobs") {
      ok = absl::SimpleAtoi(value, &jobs) && jobs >= 1;
    } else if (arg == "--holes") {
      ok = absl::SimpleAtoi(value, &holes) && holes >= 1;
    } else if (arg == "--radius") {
      ok = absl::SimpleAtod(value, &radius) && radius > 0;
    } else if (arg == "--speed-mesh") {
      speed_mesh = value;
    } else if (arg == "--markdown") {
      markdown_path = value;
    } else {
      std::cerr << "path_accuracy: unknown argument " << arg << "\n" << kUsage;
      return 2;
    }
    if (!ok) {
      std::cerr << "path_accuracy: bad value for " << arg << ": " << value << "\n";
      return 2;
    }
  }
  absl::StatusOr<std::vector<MeshFile>> meshes = ListMeshFiles(mesh_dir, names);
  if (!meshes.ok()) {
    std::cerr << "path_accuracy: " << meshes.status().message() << "\n";
    return 1;
  }

  const Variants variants;
  DistanceOptions fmm;
  fmm.method = DistanceMethod::kFastMarching;
  const DistanceOptions open_boundary;

  Table closed({"mesh", "V", "pairs", "traced median", "traced worst", "funnel median",
                "funnel worst", "default median", "default worst", "default least", "below exact",
                "points off faces", "median |L-F|/exact %", "median |F-exact|/exact %"});
  Table holed({"mesh", "pairs", "fmm median", "fmm worst", "open-boundary median",
               "open-boundary worst", "pairs detoured > 1 %", "their fmm median",
               "their open-boundary median", "median share across holes %", "points off faces"});
  Table speed({"mesh", "V", "method", "march ms (median)", "path ms (median)",
               "path / march (median)", "path / march (worst)"});
  ClosedStats all;
  // The pair whose default path is longest against the exact distance, named in the verdict.
  struct {
    double ratio = 0;
    std::string mesh;
    VertexId source = 0, target = 0;
  } worst_pair;
  std::vector<double> all_holed_fmm, all_holed_ob;
  std::vector<std::string> failures;

  for (const MeshFile& file : *meshes) {
    absl::StatusOr<TriangleMesh> loaded = LoadMesh(file.path);
    if (!loaded.ok()) {
      std::cerr << "path_accuracy: " << file.name << ": " << loaded.status().message() << "\n";
      return 1;
    }
    const TriangleMesh closed_copy = *loaded;
    const auto mesh = PreparedMesh::Create(*std::move(loaded));
    const TriangleMesh& m = mesh->mesh();
    double scale = 0;
    for (const Vec3& p : m.positions()) {
      scale = std::max({scale, std::abs(p.x), std::abs(p.y), std::abs(p.z)});
    }
    std::cerr << "path_accuracy: " << file.name << " (" << m.num_vertices() << " vertices)\n";
    std::vector<VertexId> sources, targets;
    for (int p = 1; p <= pairs; ++p) {
      sources.push_back(SourceFromSeed(m, static_cast<std::uint64_t>(p)));
      targets.push_back(TargetForSeed(m, static_cast<std::uint64_t>(p), sources.back()));
    }
    if (jobs > 1 && !cache_dir.empty() && !cached_only) {
      if (absl::Status s = PrefillExactCache(closed_copy, cache_dir, sources, jobs); !s.ok()) {
        std::cerr << "path_accuracy: " << s.message() << "\n";
        return 1;
      }
    }
    ExactGeodesics exact(closed_copy, cache_dir);
    ClosedStats stats;
    const bool timed = file.name == speed_mesh;
    std::vector<double> speed_ratio;
    std::vector<std::vector<double>> exact_fields;
    auto has_exact = [&](VertexId source) {
      return !cached_only || std::filesystem::exists(exact.CachePath(source));
    };
    for (int p = 0; p < pairs; ++p) {
      double d_exact = NAN;
      exact_fields.emplace_back();
      if (has_exact(sources[p])) {
        absl::StatusOr<ExactField> truth = exact.FromVertex(sources[p]);
        if (!truth.ok()) {
          std::cerr << "path_accuracy: " << truth.status().message() << "\n";
          return 1;
        }
        d_exact = truth->distance[targets[p]];
        exact_fields.back() = std::move(truth->distance);
      }
      if (std::isnan(d_exact) && !timed) continue;
      const SurfacePoint s = SurfacePoint::AtVertex(sources[p]);
      double march_ms = 0;
      absl::StatusOr<DistanceAnswer> answer = Fastest(
          timed ? 3 : 0, [&] { return AnswerDistanceQuery(*mesh, std::span(&s, 1), fmm); },
          march_ms);
      if (!answer.ok()) return (std::cerr << answer.status() << "\n", 1);
      absl::StatusOr<GeodesicPath> traced =
          OnePath(*mesh, sources[p], *answer, targets[p], variants.traced);
      absl::StatusOr<GeodesicPath> funnel =
          OnePath(*mesh, sources[p], *answer, targets[p], variants.funnel);
      double path_ms = 0;
      absl::StatusOr<GeodesicPath> path = Fastest(
          timed ? 3 : 0,
          [&] { return OnePath(*mesh, sources[p], *answer, targets[p], variants.rerouted); },
          path_ms);
      for (const auto* r : {&traced, &funnel, &path}) {
        if (!r->ok()) {
          failures.push_back(
              absl::StrFormat("%s pair %d: %s", file.name, p + 1, r->status().ToString()));
        }
      }
      if (!traced.ok() || !funnel.ok() || !path.ok()) continue;
      if (timed) {
        stats.march_ms.push_back(march_ms);
        stats.path_ms.push_back(path_ms);
        speed_ratio.push_back(path_ms / march_ms);
      }
      if (std::isnan(d_exact)) continue;
      stats.traced.push_back(traced->length / d_exact);
      stats.funnel.push_back(funnel->length / d_exact);
      stats.rerouted.push_back(path->length / d_exact);
      if (!(path->length / d_exact <= worst_pair.ratio)) {
        worst_pair = {path->length / d_exact, file.name, sources[p], targets[p]};
      }
      for (double r : {traced->length, funnel->length, path->length}) {
        stats.below_exact += r < d_exact * (1 - 1e-9);
      }
      stats.off_faces += PointsOffFaces(m, *path, scale);
      stats.points += path->points.size();
      stats.field_gap.push_back(std::abs(path->length - path->field_value) / d_exact);
      stats.field_error.push_back(std::abs(path->field_value - d_exact) / d_exact);
    }
    closed.AddRow(
        {file.name, std::to_string(m.num_vertices()), std::to_string(stats.rerouted.size()),
         Ratio(Median(stats.traced)), Ratio(Worst(stats.traced)), Ratio(Median(stats.funnel)),
         Ratio(Worst(stats.funnel)), Ratio(Median(stats.rerouted)), Ratio(Worst(stats.rerouted)),
         Ratio(Least(stats.rerouted)), std::to_string(stats.below_exact),
         absl::StrFormat("%d of %d", stats.off_faces, stats.points),
         PercentSignificant(Median(stats.field_gap)),
         PercentSignificant(Median(stats.field_error))});
    Append(all.traced, stats.traced);
    Append(all.funnel, stats.funnel);
    Append(all.rerouted, stats.rerouted);
    Append(all.field_gap, stats.field_gap);
    Append(all.field_error, stats.field_error);
    all.below_exact += stats.below_exact;
    all.off_faces += stats.off_faces;
    all.points += stats.points;
    if (timed) {
      speed.AddRow({file.name, std::to_string(m.num_vertices()), "fmm (closed)",
                    Fixed(Median(stats.march_ms), 2), Fixed(Median(stats.path_ms), 3),
                    Fixed(Median(speed_ratio), 4), Fixed(Worst(speed_ratio), 4)});
    }

    // The same pairs on holed copies: around the holes and across them.
    std::vector<double> fmm_ratio, ob_ratio, detoured_fmm, detoured_ob, share, ob_speed;
    std::vector<double> ob_march_ms, ob_path_ms;
    std::size_t holed_off = 0;
    for (int p = 0; p < pairs; ++p) {
      absl::StatusOr<HoledConfiguration> config =
          PunchHolesForSeed(m, static_cast<std::uint64_t>(p + 1), holes, radius);
      if (!config.ok()) continue;
      std::vector<VertexId> holed_vertex(m.num_vertices(), kInvalidIndex);
      for (VertexId v = 0; v < config->punched.original_vertex.size(); ++v) {
        holed_vertex[config->punched.original_vertex[v]] = v;
      }
      const VertexId target = holed_vertex[targets[p]];
      if (target == kInvalidIndex) continue;  // the target fell into a hole
      std::vector<double> closed_exact;
      if (config->source == sources[p]) {
        closed_exact = exact_fields[p];
      } else if (has_exact(config->source)) {
        absl::StatusOr<ExactField> truth = exact.FromVertex(config->source);
        if (!truth.ok()) return (std::cerr << truth.status() << "\n", 1);
        closed_exact = std::move(truth->distance);
      }
      if (closed_exact.empty() && !timed) continue;
      const double d_exact = closed_exact.empty() ? NAN : closed_exact[targets[p]];
      const auto holed_mesh = PreparedMesh::Create(config->punched.mesh);
      const SurfacePoint s = SurfacePoint::AtVertex(*config->punched.kept_vertex);
      double lengths[2] = {0, 0};
      for (int method = 0; method < 2; ++method) {
        double march_ms = 0;
        const bool time_this = timed && method == 1;
        absl::StatusOr<DistanceAnswer> answer = Fastest(
            time_this ? 3 : 0,
            [&] {
              return AnswerDistanceQuery(*holed_mesh, std::span(&s, 1),
                                         method == 0 ? fmm : open_boundary);
            },
            march_ms);
        if (!answer.ok()) return (std::cerr << answer.status() << "\n", 1);
        double path_ms = 0;
        absl::StatusOr<GeodesicPath> path = Fastest(
            time_this ? 3 : 0,
            [&] {
              return OnePath(*holed_mesh, *config->punched.kept_vertex, *answer, target,
                             variants.rerouted);
            },
            path_ms);
        if (!path.ok()) {
          failures.push_back(absl::StrFormat("%s holed pair %d (%s): %s", file.name, p + 1,
                                             method == 0 ? "fmm" : "open-boundary",
                                             path.status().ToString()));
          lengths[method] = NAN;
          continue;
        }
        lengths[method] = path->length;
        holed_off += PointsOffFaces(holed_mesh->mesh(), *path, scale);
        if (method == 1) {
          share.push_back(path->length > 0 ? path->across_hole_length / path->length : 0);
        }
        if (time_this) {
          ob_march_ms.push_back(march_ms);
          ob_path_ms.push_back(path_ms);
          ob_speed.push_back(path_ms / march_ms);
        }
      }
      if (std::isnan(lengths[0]) || std::isnan(lengths[1]) || std::isnan(d_exact)) continue;
      fmm_ratio.push_back(lengths[0] / d_exact);
      ob_ratio.push_back(lengths[1] / d_exact);
      if (lengths[0] > 1.01 * d_exact) {
        detoured_fmm.push_back(lengths[0] / d_exact);
        detoured_ob.push_back(lengths[1] / d_exact);
      }
    }
    holed.AddRow({file.name, std::to_string(fmm_ratio.size()), Ratio(Median(fmm_ratio)),
                  Ratio(Worst(fmm_ratio)), Ratio(Median(ob_ratio)), Ratio(Worst(ob_ratio)),
                  std::to_string(detoured_fmm.size()), Ratio(Median(detoured_fmm)),
                  Ratio(Median(detoured_ob)), Fixed(100 * Median(share), 2),
                  std::to_string(holed_off)});
    Append(all_holed_fmm, fmm_ratio);
    Append(all_holed_ob, ob_ratio);
    if (timed && !ob_speed.empty()) {
      speed.AddRow({file.name + " (holed)", std::to_string(m.num_vertices()),
                    "open-boundary (holed)", Fixed(Median(ob_march_ms), 2),
                    Fixed(Median(ob_path_ms), 3), Fixed(Median(ob_speed), 4),
                    Fixed(Worst(ob_speed), 4)});
    }
  }
  closed.AddRow(
      {"all", "", std::to_string(all.rerouted.size()), Ratio(Median(all.traced)),
       Ratio(Worst(all.traced)), Ratio(Median(all.funnel)), Ratio(Worst(all.funnel)),
       Ratio(Median(all.rerouted)), Ratio(Worst(all.rerouted)), Ratio(Least(all.rerouted)),
       std::to_string(all.below_exact), absl::StrFormat("%d of %d", all.off_faces, all.points),
       PercentSignificant(Median(all.field_gap)), PercentSignificant(Median(all.field_error))});
  holed.AddRow({"all", std::to_string(all_holed_fmm.size()), Ratio(Median(all_holed_fmm)),
                Ratio(Worst(all_holed_fmm)), Ratio(Median(all_holed_ob)),
                Ratio(Worst(all_holed_ob)), "", "", "", "", ""});

  std::ostringstream verdict;
  const double median = Median(all.rerouted), worst = Worst(all.rerouted);
  verdict << absl::StrFormat(
      "closed meshes, %d pairs: median %.4f (target <= %.3f: %s), worst %.4f (%s, source %d, "
      "target %d; target <= %.2f: %s), lengths below exact - 1e-9: %d (target 0: %s), points off "
      "their faces: %d\n",
      all.rerouted.size(), median, kMedianTarget, median <= kMedianTarget ? "met" : "MISSED", worst,
      worst_pair.mesh, worst_pair.source, worst_pair.target, kWorstTarget,
      worst <= kWorstTarget ? "met" : "MISSED", all.below_exact,
      all.below_exact == 0 ? "met" : "MISSED", all.off_faces);
  for (const std::string& f : failures) verdict << "failed: " << f << "\n";

  std::cout << "Closed meshes: path length / exact distance\n";
  closed.PrintText(std::cout);
  std::cout << "\nHoled meshes: path length / exact distance on the closed mesh\n";
  holed.PrintText(std::cout);
  std::cout << "\nSpeed (target: path / march <= " << kSpeedTarget << ")\n";
  speed.PrintText(std::cout);
  std::cout << "\n" << verdict.str();
  if (!markdown_path.empty()) {
    std::ofstream md(markdown_path);
    md << "Closed meshes, path length / exact distance (CGAL) per pair: the descent alone "
          "(traced), the funnel in its strip, and the funnel with re-routing (default). |L-F|: "
          "the default path against the field's value at the target; |F-exact|: the field's "
          "own error there.\n\n";
    closed.PrintMarkdown(md);
    md << "\nHoled meshes (" << holes << " holes of radius " << radius
       << " x sqrt(area) per pair): path length against exact distance on the closed mesh, "
          "for plain FMM (around the holes) and open-boundary (across them); \"detoured\": "
          "the pairs whose FMM path is more than 1 % longer than the closed mesh's geodesic.\n\n";
    holed.PrintMarkdown(md);
    md << "\nSpeed: tracing and straightening one path against the march of its field, each "
          "the fastest of 3 runs (target: path / march <= "
       << kSpeedTarget << ").\n\n";
    speed.PrintMarkdown(md);
    md << "\n" << verdict.str();
  }
  return failures.empty() ? 0 : 1;
}

}  // namespace
}  // namespace geodesic::bench

int main(int argc, char** argv) { return geodesic::bench::Run(argc, argv); }
