// The Prometheus endpoint (--metrics-listen): scraped over HTTP while queries run, its counters
// move with the calls made (per RPC and code, cache hits, misses and evictions, reference-cache
// hits, store reads and writes, uploads in flight) and never go backwards between scrapes.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "geodesic/v1/geodesic.grpc.pb.h"
#include "grpcpp/grpcpp.h"
#include "tests/service_test_fixture.h"

namespace geodesic::service {
namespace {

using test_support::ConnectTo;
using test_support::MakeHoledGrid;
using test_support::StartTestServer;
using test_support::TemporaryDirectory;

// One plain HTTP/1.0 GET of /metrics on 127.0.0.1:port: the status line and the body.
struct HttpResponse {
  std::string status_line;
  std::string body;
};

HttpResponse HttpGet(int port, const std::string& path) {
  HttpResponse response;
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  EXPECT_GE(fd, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<std::uint16_t>(port));
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<const sockaddr*>(&address), sizeof(address)) != 0) {
    ADD_FAILURE() << "cannot connect to the metrics port " << port;
    ::close(fd);
    return response;
  }
  const std::string request = absl::StrCat("GET ", path, " HTTP/1.0\r\nHost: 127.0.0.1\r\n\r\n");
  EXPECT_EQ(::send(fd, request.data(), request.size(), 0), static_cast<ssize_t>(request.size()));
  std::string raw;
  char buffer[8192];
  for (ssize_t n; (n = ::recv(fd, buffer, sizeof(buffer), 0)) > 0;) raw.append(buffer, n);
  ::close(fd);
  const std::size_t line_end = raw.find("\r\n");
  const std::size_t header_end = raw.find("\r\n\r\n");
  EXPECT_NE(header_end, std::string::npos) << raw.substr(0, 200);
  if (line_end == std::string::npos || header_end == std::string::npos) return response;
  response.status_line = raw.substr(0, line_end);
  response.body = raw.substr(header_end + 4);
  return response;
}

// A scrape: each sample line "name{labels} value" of the text format, by series.
using Samples = std::map<std::string, double>;

Samples Scrape(int port) {
  const HttpResponse response = HttpGet(port, "/metrics");
  EXPECT_TRUE(absl::StrContains(response.status_line, " 200")) << response.status_line;
  Samples samples;
  for (absl::string_view line : absl::StrSplit(response.body, '\n', absl::SkipEmpty())) {
    if (line.front() == '#') continue;
    const std::size_t space = line.rfind(' ');
    double value = 0;
    EXPECT_NE(space, absl::string_view::npos) << line;
    if (space == absl::string_view::npos) continue;
    EXPECT_TRUE(absl::SimpleAtod(line.substr(space + 1), &value)) << line;
    samples[std::string(line.substr(0, space))] = value;
  }
  return samples;
}

// The value of a series, failing the test when the scrape lacks it.
double Value(const Samples& samples, const std::string& series) {
  const auto it = samples.find(series);
  EXPECT_NE(it, samples.end()) << "no series " << series;
  return it == samples.end() ? -1 : it->second;
}

std::string Calls(const std::string& rpc, const std::string& code) {
  return absl::StrCat("geodesic_rpc_calls_total{code=\"", code, "\",rpc=\"", rpc,
                      "\",service=\"geodesic.v1.GeodesicService\"}");
}
std::string Errors(const std::string& rpc, const std::string& code) {
  return absl::StrCat("geodesic_rpc_errors_total{code=\"", code, "\",rpc=\"", rpc,
                      "\",service=\"geodesic.v1.GeodesicService\"}");
}

// Counters (and histogram counts and buckets) only grow: every series of `before` that is one
// is present in `after` with at least its value.
void ExpectNoCounterWentBack(const Samples& before, const Samples& after) {
  for (const auto& [series, value] : before) {
    const std::string name = series.substr(0, series.find('{'));
    const bool monotonic = absl::EndsWith(name, "_total") || absl::EndsWith(name, "_count") ||
                           absl::EndsWith(name, "_bucket") || absl::EndsWith(name, "_sum");
    if (!monotonic || !absl::StartsWith(name, "geodesic_")) continue;
    const auto it = after.find(series);
    ASSERT_NE(it, after.end()) << series << " disappeared";
    EXPECT_GE(it->second, value) << series << " went back";
  }
}

// Waits (polling, up to a minute on a loaded machine) until `series` has `expected`.
bool WaitForValue(int port, const std::string& series, double expected) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < deadline) {
    const Samples samples = Scrape(port);
    if (const auto it = samples.find(series); it != samples.end() && it->second == expected) {
      return true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

TEST(ServiceMetricsTest, NoEndpointUnlessAsked) {
  std::unique_ptr<GeodesicServer> server = StartTestServer();
  ASSERT_NE(server, nullptr);
  EXPECT_EQ(server->metrics_port(), 0);
  EXPECT_EQ(server->metrics_address(), "");
}

TEST(ServiceMetricsTest, BadOrBusyAddressesFailTheStart) {
  ServerOptions options;
  options.listen_address = "127.0.0.1:0";
  options.workers = 1;
  options.metrics_listen_address = "no-port";
  absl::StatusOr<std::unique_ptr<GeodesicServer>> bad = GeodesicServer::Start(options);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument) << bad.status();
  EXPECT_TRUE(absl::StrContains(bad.status().message(), "metrics")) << bad.status();

  options.metrics_listen_address = "127.0.0.1:0";
  std::unique_ptr<GeodesicServer> first = StartTestServer(options);
  ASSERT_NE(first, nullptr);
  ASSERT_GT(first->metrics_port(), 0);
  options.metrics_listen_address = first->metrics_address();
  absl::StatusOr<std::unique_ptr<GeodesicServer>> busy = GeodesicServer::Start(options);
  ASSERT_FALSE(busy.ok());
  EXPECT_EQ(busy.status().code(), absl::StatusCode::kUnavailable) << busy.status();
}

TEST(ServiceMetricsTest, UnknownPathsAreNotFound) {
  ServerOptions options;
  options.metrics_listen_address = "127.0.0.1:0";
  std::unique_ptr<GeodesicServer> server = StartTestServer(options);
  ASSERT_NE(server, nullptr);
  EXPECT_TRUE(absl::StrContains(HttpGet(server->metrics_port(), "/other").status_line, " 404"));
}

TEST(ServiceMetricsTest, CountersMoveWithTheCallsWhileQueriesRun) {
  // Two meshes under a cache budget that holds only the larger one: uploading the second
  // evicts the first, and querying the first again reads it back from the store.
  const TriangleMesh small = MakeHoledGrid(24);
  const TriangleMesh large = MakeHoledGrid(32);
  const std::size_t large_bytes = PreparedMesh::Create(TriangleMesh(large))->memory_bytes();
  const std::size_t small_bytes = PreparedMesh::Create(TriangleMesh(small))->memory_bytes();
  TemporaryDirectory store;
  ServerOptions options;
  options.metrics_listen_address = "127.0.0.1:0";
  options.store_directory = store.path();
  options.service.cache_bytes = large_bytes + small_bytes / 2;
  std::unique_ptr<GeodesicServer> server = StartTestServer(options);
  ASSERT_NE(server, nullptr);
  const int port = server->metrics_port();
  ASSERT_GT(port, 0);
  EXPECT_EQ(server->metrics_address(), absl::StrCat("127.0.0.1:", port));
  std::unique_ptr<client::GeodesicClient> client = ConnectTo(*server);

  const Samples start = Scrape(port);
  EXPECT_EQ(Value(start, "geodesic_uploads_in_flight"), 0);
  EXPECT_EQ(Value(start, "geodesic_mesh_cache_bytes"), 0);
  EXPECT_EQ(Value(start, "geodesic_mesh_cache_budget_bytes"),
            static_cast<double>(options.service.cache_bytes));
  EXPECT_EQ(Value(start, "geodesic_store_writes_total"), 0);
  EXPECT_EQ(Value(start, "geodesic_queue_seconds_count"), 0);

  // A scraper that runs for the whole of the queries below, checking each scrape against the
  // previous one.
  std::atomic<bool> querying{true};
  std::atomic<int> scrapes{0};
  std::thread scraper([&] {
    Samples previous = start;
    while (querying.load()) {
      Samples now = Scrape(port);
      ExpectNoCounterWentBack(previous, now);
      previous = std::move(now);
      scrapes.fetch_add(1);
    }
  });

  absl::StatusOr<v1::MeshInfo> small_info = client->UploadMesh(small, "small");
  ASSERT_TRUE(small_info.ok()) << small_info.status();
  absl::StatusOr<v1::MeshInfo> large_info = client->UploadMesh(large, "large");
  ASSERT_TRUE(large_info.ok()) << large_info.status();

  constexpr int kQueries = 12;
  client::RemoteDistanceRequest request;
  request.mesh_id = large_info->mesh_id();
  request.method = DistanceMethod::kOpenBoundary;
  for (int i = 0; i < kQueries; ++i) {
    // Three sources, each queried four times: open-boundary after the first reuses the cached
    // plain-FMM reference.
    request.sources = {SurfacePoint::AtVertex(static_cast<VertexId>(i % 3))};
    absl::StatusOr<client::RemoteDistanceResult> result = client->ComputeDistance(request);
    ASSERT_TRUE(result.ok()) << result.status();
  }
  request.mesh_id = small_info->mesh_id();  // evicted: read back from the store
  request.sources = {SurfacePoint::AtVertex(0)};
  ASSERT_TRUE(client->ComputeDistance(request).ok());
  request.mesh_id = std::string(32, 'a');  // never uploaded
  absl::StatusOr<client::RemoteDistanceResult> unknown = client->ComputeDistance(request);
  ASSERT_EQ(unknown.status().code(), absl::StatusCode::kNotFound) << unknown.status();

  // An upload that sent its header and waits is in flight until it is cancelled.
  {
    std::unique_ptr<v1::GeodesicService::Stub> stub = v1::GeodesicService::NewStub(
        grpc::CreateChannel(server->address(), grpc::InsecureChannelCredentials()));
    grpc::ClientContext context;
    v1::MeshInfo info;
    std::unique_ptr<grpc::ClientWriter<v1::MeshChunk>> writer = stub->UploadMesh(&context, &info);
    v1::MeshChunk header;
    header.mutable_header()->mutable_raw()->set_num_vertices(3);
    header.mutable_header()->mutable_raw()->set_num_faces(1);
    ASSERT_TRUE(writer->Write(header));
    EXPECT_TRUE(WaitForValue(port, "geodesic_uploads_in_flight", 1));
    context.TryCancel();
    EXPECT_FALSE(writer->Finish().ok());
  }
  EXPECT_TRUE(WaitForValue(port, "geodesic_uploads_in_flight", 0));

  querying.store(false);
  scraper.join();
  EXPECT_GT(scrapes.load(), 0);

  const Samples end = Scrape(port);
  ExpectNoCounterWentBack(start, end);
  EXPECT_EQ(Value(end, Calls("UploadMesh", "OK")), 2);
  EXPECT_EQ(Value(end, Calls("ComputeDistance", "OK")), kQueries + 1);
  EXPECT_EQ(Value(end, Calls("ComputeDistance", "NOT_FOUND")), 1);
  EXPECT_EQ(Value(end, Errors("ComputeDistance", "NOT_FOUND")), 1);
  EXPECT_EQ(end.count(Errors("ComputeDistance", "OK")), 0u) << "an OK call counted as an error";
  // Every computation waited and marched once.
  EXPECT_EQ(Value(end, "geodesic_queue_seconds_count"), kQueries + 1);
  EXPECT_EQ(Value(end, "geodesic_compute_seconds_count"), kQueries + 1);
  EXPECT_EQ(Value(end, "geodesic_compute_seconds_bucket{le=\"+Inf\"}"), kQueries + 1);
  EXPECT_GT(Value(end, "geodesic_compute_seconds_sum"), 0);
  EXPECT_EQ(Value(end, "geodesic_computes_total"), kQueries + 1);
  // Nine of the twelve queries on the large mesh found their reference cached.
  EXPECT_EQ(Value(end, "geodesic_reference_cache_hits_total"), kQueries - 3);
  EXPECT_GT(Value(end, "geodesic_reference_cache_bytes"), 0);
  // The large mesh's queries found it in memory; the small one was evicted by the large one's
  // upload, then read back (evicting the large one in turn).
  EXPECT_GE(Value(end, "geodesic_mesh_cache_hits_total"), kQueries);
  EXPECT_GE(Value(end, "geodesic_mesh_cache_misses_total"), 2);
  EXPECT_GE(Value(end, "geodesic_mesh_cache_evictions_total"), 2);
  EXPECT_GT(Value(end, "geodesic_mesh_cache_bytes"), 0);
  EXPECT_LE(Value(end, "geodesic_mesh_cache_bytes"),
            static_cast<double>(options.service.cache_bytes));
  EXPECT_EQ(Value(end, "geodesic_store_writes_total"), 2);
  EXPECT_EQ(Value(end, "geodesic_store_reads_total"), 1);
  EXPECT_EQ(Value(end, "geodesic_store_read_errors_total"), 0);
  EXPECT_EQ(Value(end, "geodesic_store_reloads_total"), 1);
  EXPECT_EQ(Value(end, "geodesic_uploads_total"), 2);
  // The metrics and ServiceStats are the same counters.
  EXPECT_EQ(Value(end, "geodesic_reference_cache_hits_total"),
            static_cast<double>(server->stats().reference_cache.hits));
}

}  // namespace
}  // namespace geodesic::service
