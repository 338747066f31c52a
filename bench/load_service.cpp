// Load benchmark of the gRPC service, with its own client (no ghz/grpcurl on Debian).
//
//   load_service [--mesh PATH] [--holes K] [--radius R] [--seed S] [--duration SECONDS]
//                [--clients 1,2,4,8] [--workers 1,2] [--upload-grid N] [--markdown OUT]
//
// Runs an in-process geodesic server on 127.0.0.1 (ephemeral port) and measures:
//  1. round trip: one client, sequential open-boundary queries (each from a new source, so the
//     server marches the reference too) against PreparedMesh::Compute of the same queries in
//     this process; ratio of medians (target <= 1.2);
//  2. throughput and latency: for each worker count, C client threads (each with its own
//     channel) issue open-boundary queries back to back for --duration seconds: queries/s,
//     p50 and p99 latency, and the speed-up of the largest worker count over 1 worker at the
//     same client count (target >= 1.8 for 2 workers);
//  3. upload of an N x N grid (default 1000: 1,002,001 vertices, 2M faces) as raw arrays, end to
//     end (chunked transfer, validation, hashing, boundary analysis, solver precomputation),
//     with the in-process share of TriangleMesh::Create and PreparedMesh::Create (target <= 3 s);
//  4. the same grid as an OFF file uploaded as `geodesic --server ADDR upload FILE` does it (read
//     the file, parse it into a mesh, hash it, send it; the server validates, prepares and
//     acknowledges), each step's time and share of the end-to-end time (target <= 1.5 s).
// Every source comes from SourceFromSeed(seed, query index), so runs are repeatable.
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "bench/bench_common.h"
#include "client/geodesic_client.h"
#include "common/mesh_id.h"
#include "core/file_bytes.h"
#include "core/hole_punching.h"
#include "core/huge_pages.h"
#include "core/mesh_io.h"
#include "core/prepared_mesh.h"
#include "core/status_macros.h"
#include "server/geodesic_server.h"

namespace geodesic::bench {
namespace {

using client::GeodesicClient;
using client::RemoteDistanceRequest;
using Clock = std::chrono::steady_clock;

double MillisecondsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

// CPU seconds (user + system) this process has used so far, all threads.
double ProcessCpuSeconds() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
}

double Percentile(std::vector<double> values, double p) {
  if (values.empty()) return std::nan("");
  std::sort(values.begin(), values.end());
  const std::size_t index =
      static_cast<std::size_t>(p * static_cast<double>(values.size() - 1) + 0.5);
  return values[std::min(index, values.size() - 1)];
}

struct Options {
  std::string mesh = std::string(kDefaultMeshDir) + "/lucy.obj";
  int holes = 3;
  double radius = 0.05;
  std::uint64_t seed = 1;
  double duration_s = 4;
  std::vector<int> clients = {1, 2, 4, 8};
  std::vector<int> workers = {1, 2};
  int upload_grid = 1000;
  int round_trip_queries = 60;
  std::string markdown;
};

bool ParseIntList(const std::string& text, std::vector<int>* out) {
  out->clear();
  for (const std::string& part : SplitList(text)) {
    int value = 0;
    if (!absl::SimpleAtoi(part, &value) || value < 1) return false;
    out->push_back(value);
  }
  return !out->empty();
}

int Usage(const std::string& message) {
  std::cerr << "load_service: " << message << "\n"
            << "usage: load_service [--mesh PATH] [--holes K] [--radius R] [--seed S]\n"
               "                    [--duration SECONDS] [--clients 1,2,4,8] [--workers 1,2]\n"
               "                    [--upload-grid N] [--round-trip-queries Q] [--markdown OUT]\n";
  return 2;
}

std::unique_ptr<service::GeodesicServer> StartServer(int workers, std::ostream* log = nullptr) {
  service::ServerOptions options;
  options.log = log;
  options.listen_address = "127.0.0.1:0";
  options.workers = workers;
  absl::StatusOr<std::unique_ptr<service::GeodesicServer>> server =
      service::GeodesicServer::Start(options);
  if (!server.ok()) {
    std::cerr << "load_service: " << server.status() << "\n";
    std::exit(1);
  }
  return *std::move(server);
}

RemoteDistanceRequest Query(const std::string& mesh_id, const TriangleMesh& mesh,
                            std::uint64_t seed, std::uint64_t index) {
  RemoteDistanceRequest request;
  request.mesh_id = mesh_id;
  request.method = DistanceMethod::kOpenBoundary;
  request.lambda = 0.5;
  request.sources = {SurfacePoint::AtVertex(SourceFromSeed(mesh, seed * 1000003 + index))};
  return request;
}

// A number of the server's request-log line `line` (" key=value"), NaN when absent.
double LogField(const std::string& line, const std::string& key) {
  const std::size_t at = line.find(" " + key + "=");
  double value = std::nan("");
  if (at != std::string::npos) {
    const std::size_t begin = at + key.size() + 2;
    if (!absl::SimpleAtod(line.substr(begin, line.find(' ', begin) - begin), &value)) {
      value = std::nan("");
    }
  }
  return value;
}

// Section 4: uploads the mesh file at `path` three times as the CLI's upload command does
// (LoadMesh, then GeodesicClient::UploadMesh of the mesh), each to a fresh server, and appends
// the median of every step to `report`: read and parse (with the client's validation) in this
// process, hash (the id the upload carries), and of the call the server's receive, validate and
// prepare times (its request log) and the rest (hashing again, storing, acknowledging).
absl::Status ReportFileUpload(const std::string& path, std::string& report) {
  std::vector<double> read_ms, parse_ms, hash_ms, call_ms, receive_ms, validate_ms, prepare_ms,
      total_ms;
  std::size_t vertices = 0, file_bytes = 0;
  for (int r = 0; r < 3; ++r) {
    std::ostringstream server_log;
    std::unique_ptr<service::GeodesicServer> server = StartServer(1, &server_log);
    std::unique_ptr<GeodesicClient> client = GeodesicClient::Connect(server->address());
    const Clock::time_point start = Clock::now();
    ASSIGN_OR_RETURN(const std::string bytes, ReadFileBytes(path));
    read_ms.push_back(MillisecondsSince(start));
    Clock::time_point phase = Clock::now();
    ASSIGN_OR_RETURN(const TriangleMesh mesh, LoadMeshFromBytes(bytes, "off"));
    parse_ms.push_back(MillisecondsSince(phase));
    phase = Clock::now();
    const MeshId id = MeshId::Of(mesh);
    hash_ms.push_back(MillisecondsSince(phase));
    if (id.str().empty()) return absl::InternalError("empty mesh id");
    phase = Clock::now();
    ASSIGN_OR_RETURN(const v1::MeshInfo info, client->UploadMesh(mesh, "grid"));
    call_ms.push_back(MillisecondsSince(phase));
    total_ms.push_back(MillisecondsSince(start));
    vertices = info.num_vertices();
    file_bytes = bytes.size();
    server->Shutdown();  // every log line is written
    std::istringstream lines(server_log.str());
    for (std::string line; std::getline(lines, line);) {
      if (line.find("rpc=UploadMesh") == std::string::npos) continue;
      receive_ms.push_back(LogField(line, "receive_ms"));
      validate_ms.push_back(LogField(line, "validate_ms"));
      prepare_ms.push_back(LogField(line, "prepare_ms"));
    }
  }
  const double total = Median(total_ms);
  const double call = Median(call_ms), receive = Median(receive_ms), validate = Median(validate_ms),
               prepare = Median(prepare_ms);
  Table table({"step", "ms", "share %"});
  auto row = [&](const std::string& step, double ms) {
    table.AddRow({step, Fixed(ms, 0), Percent(ms / total, 1)});
  };
  row("client: read the file", Median(read_ms));
  row("client: parse it into a mesh (with validation)", Median(parse_ms));
  row("client: hash (the id the upload carries)", Median(hash_ms));
  row("send: call start to last chunk received (server)", receive);
  row("server: validate (TriangleMesh::Create)", validate);
  row("server: prepare (PreparedMesh::Create)", prepare);
  row("acknowledge: the rest of the call (server hash, store, answer)",
      call - receive - validate - prepare);
  table.AddRow({absl::StrFormat("end to end (%d vertices, %.1f MB OFF), median of 3", vertices,
                                static_cast<double>(file_bytes) / 1e6),
                Fixed(total, 0),
                total <= 1500 ? "target <= 1500 ms: met" : "target <= 1500 ms: NOT met"});
  std::ostringstream text;
  report +=
      "\nUpload of the same grid as an OFF file, as `geodesic --server ADDR upload FILE` does it "
      "(medians of 3; the server's steps from its request log):\n\n";
  table.PrintMarkdown(text);
  report += text.str();
  std::cout << "\n";
  table.PrintText(std::cout);
  return absl::OkStatus();
}

struct LoadResult {
  int workers = 0;
  int clients = 0;
  std::size_t queries = 0;
  std::size_t errors = 0;
  double seconds = 0;
  double p50_ms = 0;
  double p99_ms = 0;
  std::uint64_t cache_hits = 0;
  double cpu_cores = 0;  // CPU time this process got / wall time: how many cores it really had
  double qps() const { return static_cast<double>(queries) / seconds; }
};

LoadResult RunLoad(int workers, int clients, const TriangleMesh& mesh, const Options& options,
                   std::uint64_t* next_query) {
  std::unique_ptr<service::GeodesicServer> server = StartServer(workers);
  std::string mesh_id;
  {
    absl::StatusOr<v1::MeshInfo> info =
        GeodesicClient::Connect(server->address())->UploadMesh(mesh);
    if (!info.ok()) {
      std::cerr << "load_service: upload failed: " << info.status() << "\n";
      std::exit(1);
    }
    mesh_id = info->mesh_id();
  }
  std::vector<std::vector<double>> latencies(clients);
  std::atomic<std::size_t> errors{0};
  std::atomic<std::uint64_t> counter{*next_query};
  const double cpu_start = ProcessCpuSeconds();
  const Clock::time_point start = Clock::now();
  const Clock::time_point stop =
      start + std::chrono::microseconds(static_cast<long long>(options.duration_s * 1e6));
  std::vector<std::thread> threads;
  for (int c = 0; c < clients; ++c) {
    threads.emplace_back([&, c] {
      std::unique_ptr<GeodesicClient> client = GeodesicClient::Connect(server->address());
      while (Clock::now() < stop) {
        const RemoteDistanceRequest request =
            Query(mesh_id, mesh, options.seed, counter.fetch_add(1));
        const Clock::time_point sent = Clock::now();
        if (client->ComputeDistance(request).ok()) {
          latencies[c].push_back(MillisecondsSince(sent));
        } else {
          ++errors;
        }
      }
    });
  }
  for (std::thread& t : threads) t.join();
  LoadResult result;
  result.seconds = MillisecondsSince(start) / 1000;
  result.cpu_cores = (ProcessCpuSeconds() - cpu_start) / result.seconds;
  result.workers = workers;
  result.clients = clients;
  std::vector<double> all;
  for (const std::vector<double>& l : latencies) all.insert(all.end(), l.begin(), l.end());
  result.queries = all.size();
  result.errors = errors.load();
  result.p50_ms = Percentile(all, 0.5);
  result.p99_ms = Percentile(all, 0.99);
  result.cache_hits = server->stats().reference_cache.hits;
  *next_query = counter.load();
  return result;
}

int Main(int argc, char** argv) {
  Options options;
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (flag == "--help" || flag == "-h") {
      Usage("measures the gRPC service's round trip, throughput and upload time");
      return 0;
    }
    if (i + 1 >= argc) return Usage(flag + " needs a value (or is unknown)");
    const std::string value = argv[++i];
    bool ok = true;
    if (flag == "--mesh") {
      options.mesh = value;
    } else if (flag == "--holes") {
      ok = absl::SimpleAtoi(value, &options.holes) && options.holes >= 0;
    } else if (flag == "--radius") {
      ok = absl::SimpleAtod(value, &options.radius) && options.radius > 0;
    } else if (flag == "--seed") {
      ok = absl::SimpleAtoi(value, &options.seed);
    } else if (flag == "--duration") {
      ok = absl::SimpleAtod(value, &options.duration_s) && options.duration_s > 0;
    } else if (flag == "--clients") {
      ok = ParseIntList(value, &options.clients);
    } else if (flag == "--workers") {
      ok = ParseIntList(value, &options.workers);
    } else if (flag == "--upload-grid") {
      ok = absl::SimpleAtoi(value, &options.upload_grid) && options.upload_grid >= 0;
    } else if (flag == "--round-trip-queries") {
      ok = absl::SimpleAtoi(value, &options.round_trip_queries) && options.round_trip_queries > 0;
    } else if (flag == "--markdown") {
      options.markdown = value;
    } else {
      return Usage("unknown flag " + flag);
    }
    if (!ok) return Usage(absl::StrCat("bad value for ", flag, ": '", value, "'"));
  }

  absl::StatusOr<TriangleMesh> loaded = LoadMesh(options.mesh);
  if (!loaded.ok()) {
    std::cerr << "load_service: " << loaded.status() << "\n";
    return 1;
  }
  TriangleMesh mesh = *std::move(loaded);
  if (options.holes > 0) {
    HolePunchOptions punch;
    punch.num_holes = options.holes;
    punch.radius_fraction = options.radius;
    punch.seed = options.seed;
    absl::StatusOr<PunchedMesh> punched = PunchHoles(mesh, punch);
    if (!punched.ok()) {
      std::cerr << "load_service: " << punched.status() << "\n";
      return 1;
    }
    mesh = std::move(punched->mesh);
  }
  std::shared_ptr<const PreparedMesh> local = PreparedMesh::Create(std::move(mesh));
  const TriangleMesh& m = local->mesh();

  double load_average = 0;
  if (std::FILE* f = std::fopen("/proc/loadavg", "r")) {
    if (std::fscanf(f, "%lf", &load_average) != 1) load_average = 0;
    std::fclose(f);
  }
  std::string report;
  absl::StrAppendFormat(&report,
                        "Mesh: %s with %d holes punched (radius %g * sqrt(area), seed %d): %d "
                        "vertices, %d faces, %d boundary loops. Machine: %d hardware threads, load "
                        "average %.2f at the start. Queries: open-boundary, lambda 0.5, one source "
                        "vertex each, a new source per query (the reference is marched every "
                        "time).\n\n",
                        options.mesh, options.holes, options.radius, options.seed, m.num_vertices(),
                        m.num_faces(), local->analysis().boundary_loops.size(),
                        std::thread::hardware_concurrency(), load_average);

  // 1. Round trip against in-process compute, sequentially, the same queries.
  std::uint64_t next_query = 0;
  {
    std::unique_ptr<service::GeodesicServer> server = StartServer(1);
    std::unique_ptr<GeodesicClient> client = GeodesicClient::Connect(server->address());
    absl::StatusOr<v1::MeshInfo> info = client->UploadMesh(m);
    if (!info.ok()) {
      std::cerr << "load_service: upload failed: " << info.status() << "\n";
      return 1;
    }
    std::vector<double> remote_ms, local_ms, server_ms;
    for (int q = 0; q < options.round_trip_queries; ++q) {
      const RemoteDistanceRequest request = Query(info->mesh_id(), m, options.seed, next_query++);
      DistanceQuery query;
      query.sources = request.sources;
      query.method = request.method;
      query.lambda = request.lambda;
      // One thread, as the server's one worker has (an idle second one would run an uncached
      // reference beside the march, AnswerWithNewReference).
      query.execution.threads = 1;
      absl::StatusOr<DistanceResult> in_process;
      absl::StatusOr<client::RemoteDistanceResult> remote;
      // Alternate which goes first, so neither side always runs on caches the other warmed.
      for (int side = 0; side < 2; ++side) {
        const Clock::time_point start = Clock::now();
        if ((side + q) % 2 == 0) {
          in_process = local->Compute(query);
          local_ms.push_back(MillisecondsSince(start));
        } else {
          remote = client->ComputeDistance(request);
          remote_ms.push_back(MillisecondsSince(start));
        }
      }
      if (!in_process.ok() || !remote.ok()) {
        std::cerr << "load_service: query failed\n";
        return 1;
      }
      server_ms.push_back(remote->compute_ms);
      if (remote->distance != in_process->distance) {
        std::cerr << "load_service: remote and in-process results differ\n";
        return 1;
      }
    }
    Table table({"path", "p50 ms", "p99 ms", "vs in-process (p50)"});
    const double local_p50 = Percentile(local_ms, 0.5);
    table.AddRow({"in-process PreparedMesh::Compute", Fixed(local_p50, 2),
                  Fixed(Percentile(local_ms, 0.99), 2), "1.00"});
    table.AddRow({"remote, compute on the server's worker", Fixed(Percentile(server_ms, 0.5), 2),
                  Fixed(Percentile(server_ms, 0.99), 2),
                  Fixed(Percentile(server_ms, 0.5) / local_p50, 2)});
    table.AddRow({"remote round trip (client)", Fixed(Percentile(remote_ms, 0.5), 2),
                  Fixed(Percentile(remote_ms, 0.99), 2),
                  Fixed(Percentile(remote_ms, 0.5) / local_p50, 2)});
    // The same query both ways, so the per-query ratio cancels the sources' different costs.
    std::vector<double> ratios;
    for (std::size_t q = 0; q < remote_ms.size(); ++q) ratios.push_back(remote_ms[q] / local_ms[q]);
    std::ostringstream text;
    absl::StrAppendFormat(&report,
                          "Round trip, %d sequential queries, 1 client, 1 worker (results checked "
                          "equal to in-process):\n\n",
                          options.round_trip_queries);
    table.PrintMarkdown(text);
    report += text.str();
    absl::StrAppendFormat(&report,
                          "\nMedian over queries of (round trip / in-process) for the same query: "
                          "%.2f.\n\n",
                          Median(ratios));
    std::printf("median per-query ratio round trip / in-process: %.2f\n", Median(ratios));
    table.PrintText(std::cout);
    std::cout << "\n";
  }

  // 2. Throughput and latency.
  {
    std::vector<LoadResult> results;
    for (int workers : options.workers) {
      for (int clients : options.clients) {
        results.push_back(RunLoad(workers, clients, m, options, &next_query));
        const LoadResult& r = results.back();
        std::printf(
            "workers %d clients %d: %.1f q/s, p50 %.1f ms, p99 %.1f ms, %zu queries, %.2f cores\n",
            r.workers, r.clients, r.qps(), r.p50_ms, r.p99_ms, r.queries, r.cpu_cores);
      }
    }
    Table table({"workers", "clients", "queries/s", "p50 ms", "p99 ms", "queries", "errors",
                 "cache hits", "CPU cores used", "vs 1 worker"});
    for (const LoadResult& r : results) {
      double base = std::nan("");
      for (const LoadResult& b : results) {
        if (b.workers == 1 && b.clients == r.clients) base = b.qps();
      }
      table.AddRow({absl::StrCat(r.workers), absl::StrCat(r.clients), Fixed(r.qps(), 1),
                    Fixed(r.p50_ms, 1), Fixed(r.p99_ms, 1), absl::StrCat(r.queries),
                    absl::StrCat(r.errors), absl::StrCat(r.cache_hits), Fixed(r.cpu_cores, 2),
                    Fixed(r.qps() / base, 2)});
    }
    std::ostringstream text;
    absl::StrAppendFormat(&report,
                          "Throughput, %g s per configuration, each client on its own channel "
                          "issuing queries back to back (\"CPU cores used\": CPU time of the "
                          "whole process, server and clients, per second of wall time; below "
                          "the worker count means other processes had the cores):\n\n",
                          options.duration_s);
    table.PrintMarkdown(text);
    report += text.str() + "\n";
    table.PrintText(std::cout);
    std::cout << "\n";
  }

  // 3. Upload of a large mesh.
  if (options.upload_grid > 0) {
    const int n = options.upload_grid;
    std::vector<Vec3> positions;
    std::vector<Triangle> triangles;
    AppendFlatGrid(n, positions, triangles);
    Clock::time_point start = Clock::now();
    absl::StatusOr<TriangleMesh> created = TriangleMesh::Create(positions, triangles);
    const double create_ms = MillisecondsSince(start);
    if (!created.ok()) {
      std::cerr << "load_service: " << created.status() << "\n";
      return 1;
    }
    start = Clock::now();
    std::shared_ptr<const PreparedMesh> prepared = PreparedMesh::Create(*std::move(created));
    const double prepare_ms = MillisecondsSince(start);
    prepared.reset();

    // The server's log lines split each upload into receive, validate and prepare.
    std::ostringstream server_log;
    std::unique_ptr<service::GeodesicServer> server = StartServer(1, &server_log);
    std::unique_ptr<GeodesicClient> client = GeodesicClient::Connect(server->address());
    std::vector<double> upload_ms;
    std::string mesh_id;
    for (int r = 0; r < 3; ++r) {
      start = Clock::now();
      absl::StatusOr<v1::MeshInfo> info = client->UploadMesh(positions, triangles);
      upload_ms.push_back(MillisecondsSince(start));
      if (!info.ok()) {
        std::cerr << "load_service: large upload failed: " << info.status() << "\n";
        return 1;
      }
      mesh_id = info->mesh_id();
      if (!client->DeleteMesh(mesh_id).ok()) return 1;  // so the next upload is not a duplicate
    }
    // A re-upload of a stored mesh: transfer and hashing only.
    if (!client->UploadMesh(positions, triangles).ok()) return 1;
    start = Clock::now();
    absl::StatusOr<v1::MeshInfo> again = client->UploadMesh(positions, triangles);
    const double duplicate_ms = MillisecondsSince(start);
    if (!again.ok() || !again->already_stored()) return 1;
    server->Shutdown();  // every log line is written

    // receive_ms / validate_ms / prepare_ms of the three first uploads.
    std::vector<double> receive_ms, validate_ms, server_prepare_ms;
    std::istringstream lines(server_log.str());
    for (std::string line; std::getline(lines, line);) {
      if (line.find("rpc=UploadMesh") == std::string::npos ||
          line.find("already_stored=false") == std::string::npos) {
        continue;
      }
      receive_ms.push_back(LogField(line, "receive_ms"));
      validate_ms.push_back(LogField(line, "validate_ms"));
      server_prepare_ms.push_back(LogField(line, "prepare_ms"));
    }

    Table table({"step", "ms"});
    table.AddRow({absl::StrFormat("upload %dx%d grid (%d vertices), end to end, median of 3", n, n,
                                  positions.size()),
                  Fixed(Percentile(upload_ms, 0.5), 0)});
    table.AddRow(
        {"  server: call start to last chunk received (median)", Fixed(Median(receive_ms), 0)});
    table.AddRow(
        {"  server: validating (TriangleMesh::Create, median)", Fixed(Median(validate_ms), 0)});
    table.AddRow({"  server: preparing (PreparedMesh::Create, median)",
                  Fixed(Median(server_prepare_ms), 0)});
    table.AddRow({"re-upload of the stored mesh (recognised by its hash)", Fixed(duplicate_ms, 0)});
    table.AddRow({"for comparison, in this process: TriangleMesh::Create", Fixed(create_ms, 0)});
    table.AddRow({"for comparison, in this process: PreparedMesh::Create", Fixed(prepare_ms, 0)});
    std::ostringstream text;
    report += "Upload of a large mesh as raw arrays (1 MiB messages), end to end:\n\n";
    table.PrintMarkdown(text);
    report += text.str();
    table.PrintText(std::cout);

    // 4. The CLI's upload of an OFF file, step by step.
    absl::StatusOr<TriangleMesh> grid = TriangleMesh::Create(positions, triangles);
    if (!grid.ok()) return 1;
    const std::string off_path = (std::filesystem::temp_directory_path() /
                                  absl::StrFormat("load_service_grid_%d.off", getpid()))
                                     .string();
    if (absl::Status written = WriteMesh(*grid, off_path); !written.ok()) {
      std::cerr << "load_service: " << written << "\n";
      return 1;
    }
    grid = absl::InternalError("released");
    if (absl::Status uploaded = ReportFileUpload(off_path, report); !uploaded.ok()) {
      std::filesystem::remove(off_path);
      std::cerr << "load_service: file upload: " << uploaded << "\n";
      return 1;
    }
    std::filesystem::remove(off_path);
  }

  if (!options.markdown.empty()) {
    std::ofstream out(options.markdown);
    out << report;
    if (!out) {
      std::cerr << "load_service: cannot write " << options.markdown << "\n";
      return 1;
    }
  }
  return 0;
}

}  // namespace
}  // namespace geodesic::bench

// The service's binaries allocate on huge pages (core/huge_pages.h); so does the server this
// program runs in process, and the client it plays.
int main(int argc, char** argv) {
  geodesic::ReexecWithMallocHugePages(argv);
  return geodesic::bench::Main(argc, argv);
}
