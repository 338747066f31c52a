// The service at scale: a mesh of more than a million vertices uploads and streams back, eight
// concurrent clients x 200 mixed queries get correct results, and cancelled or timed-out
// queries stop promptly.
#include <malloc.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "client/geodesic_client.h"
#include "core/prepared_mesh.h"
#include "gtest/gtest.h"
#include "server/geodesic_server.h"
#include "tests/analytic_meshes.h"
#include "tests/service_test_fixture.h"

namespace geodesic::service {
namespace {

// The client library and the test fixture (tests/service_test_fixture.h), throughout.
using namespace client;        // NOLINT(google-build-using-namespace)
using namespace test_support;  // NOLINT(google-build-using-namespace)
using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

TEST(ServiceScaleTest, AMillionVertexMeshUploadsAndStreamsBack) {
  std::unique_ptr<GeodesicServer> server = StartTestServer();
  ASSERT_NE(server, nullptr);
  std::unique_ptr<GeodesicClient> client = ConnectTo(*server);
  std::shared_ptr<const PreparedMesh> local =
      PreparedMesh::Create(analytic::MakeGrid(1000, 1000, 1.0));
  ASSERT_GE(local->mesh().num_vertices(), 1'000'000u);

  const Clock::time_point start = Clock::now();
  absl::StatusOr<v1::MeshInfo> info = client->UploadMesh(local->mesh());
  const double upload_s = SecondsSince(start);
  ASSERT_TRUE(info.ok()) << info.status();
  std::printf("upload of %zu vertices: %.2f s\n", local->mesh().num_vertices(), upload_s);
  EXPECT_EQ(info->num_vertices(), local->mesh().num_vertices());
  EXPECT_EQ(info->num_faces(), local->mesh().num_faces());
  EXPECT_EQ(info->boundary_loops_size(), 1);

  RemoteDistanceRequest request;
  request.mesh_id = info->mesh_id();
  request.method = DistanceMethod::kFastMarching;
  request.sources = {SurfacePoint::AtVertex(500 * 1001 + 500)};
  request.return_shadow = true;
  absl::StatusOr<RemoteDistanceResult> remote = client->ComputeDistance(request);
  ASSERT_TRUE(remote.ok()) << remote.status();
  std::printf("remote fmm: compute %.0f ms\n", remote->compute_ms);
  EXPECT_EQ(remote->shadow.size(), local->mesh().num_vertices());
  EXPECT_TRUE(BitwiseEqual(remote->distance, LocalCompute(*local, request).distance));
}

// A random query on `mesh`: either method, lambda in [0, 1], one to four sources that are
// vertices or face points. A third of the queries reuse one of a few fixed source sets, so
// reference fields are served from the cache as well as computed.
RemoteDistanceRequest RandomRequest(const std::string& mesh_id, const TriangleMesh& mesh,
                                    std::mt19937& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  RemoteDistanceRequest request;
  request.mesh_id = mesh_id;
  request.method = unit(rng) < 0.5 ? DistanceMethod::kFastMarching : DistanceMethod::kOpenBoundary;
  request.lambda = unit(rng);
  if (unit(rng) < 1.0 / 3) {
    const int set = static_cast<int>(rng() % 5);
    request.sources = {SurfacePoint::AtVertex(static_cast<VertexId>(set * 97)),
                       SurfacePoint::InFace(static_cast<FaceId>(set * 131), {0.2, 0.3, 0.5})};
    return request;
  }
  const int num_sources = 1 + static_cast<int>(rng() % 4);
  for (int k = 0; k < num_sources; ++k) {
    if (unit(rng) < 0.5) {
      request.sources.push_back(
          SurfacePoint::AtVertex(static_cast<VertexId>(rng() % mesh.num_vertices())));
    } else {
      const double b0 = unit(rng);
      const double b1 = unit(rng) * (1 - b0);
      request.sources.push_back(SurfacePoint::InFace(static_cast<FaceId>(rng() % mesh.num_faces()),
                                                     {b0, b1, 1 - b0 - b1}));
    }
  }
  return request;
}

// 8 clients x 200 random queries (ComputeDistance, and every tenth a BatchCompute of three) on
// a small mesh with holes: no errors, and every field equals the local computation bit for bit.
TEST(ServiceScaleTest, EightClientsTimesTwoHundredMixedQueriesAreAllCorrect) {
  ServerOptions options;
  options.workers = 2;
  std::unique_ptr<GeodesicServer> server = StartTestServer(options);
  ASSERT_NE(server, nullptr);
  std::shared_ptr<const PreparedMesh> local = PreparedMesh::Create(MakeHoledGrid(40));
  std::string mesh_id;
  {
    absl::StatusOr<v1::MeshInfo> info = ConnectTo(*server)->UploadMesh(local->mesh());
    ASSERT_TRUE(info.ok()) << info.status();
    ASSERT_EQ(info->boundary_loops_size(), 3);
    mesh_id = info->mesh_id();
  }

  constexpr int kClients = 8;
  constexpr int kQueriesPerClient = 200;
  constexpr int kBatchSize = 3;
  std::atomic<int> correct{0};  // fields equal to the local ones
  std::atomic<std::uint64_t> computations{0};
  std::vector<std::string> failures(kClients);
  const Clock::time_point start = Clock::now();
  std::vector<std::thread> threads;
  for (int c = 0; c < kClients; ++c) {
    threads.emplace_back([&, c] {
      std::mt19937 rng(1000 + c);
      std::unique_ptr<GeodesicClient> client = ConnectTo(*server);  // its own channel
      const auto check = [&](int q, const absl::StatusOr<RemoteDistanceResult>& result,
                             const RemoteDistanceRequest& request) {
        if (!result.ok()) {
          failures[c] += "query " + std::to_string(q) + ": " + result.status().ToString() + "; ";
        } else if (!BitwiseEqual(result->distance, LocalCompute(*local, request).distance)) {
          failures[c] += "query " + std::to_string(q) + " differs; ";
        } else {
          ++correct;
        }
      };
      for (int q = 0; q < kQueriesPerClient; ++q) {
        if (q % 10 == 9) {
          std::vector<RemoteDistanceRequest> batch;
          for (int k = 0; k < kBatchSize; ++k) {
            batch.push_back(RandomRequest(mesh_id, local->mesh(), rng));
          }
          auto results = client->BatchCompute(batch);
          computations += kBatchSize;
          if (!results.ok()) {
            failures[c] += "batch " + std::to_string(q) + ": " + results.status().ToString();
            continue;
          }
          for (int k = 0; k < kBatchSize; ++k) check(q, (*results)[k], batch[k]);
        } else {
          const RemoteDistanceRequest request = RandomRequest(mesh_id, local->mesh(), rng);
          check(q, client->ComputeDistance(request), request);
          ++computations;
        }
      }
    });
  }
  for (std::thread& t : threads) t.join();
  std::printf("%d queries from %d clients in %.2f s\n", kClients * kQueriesPerClient, kClients,
              SecondsSince(start));
  for (int c = 0; c < kClients; ++c) EXPECT_EQ(failures[c], "") << "client " << c;
  // Every field correct: 180 single queries and 20 batches of three per client.
  constexpr int kFields = kClients * (kQueriesPerClient / 10 * (9 + kBatchSize));
  EXPECT_EQ(computations.load(), static_cast<std::uint64_t>(kFields));
  EXPECT_EQ(correct.load(), kFields);
  EXPECT_EQ(server->stats().computes, computations.load());
  EXPECT_GT(server->stats().reference_cache.hits, 0u);
  // A client may read its last result before the worker has released that task (it does so
  // after the final write completes), so idle is awaited, up to 5 s, as in the bad-input table.
  for (int i = 0; i < 5000 && server->tasks_in_flight() != 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  EXPECT_EQ(server->tasks_in_flight(), 0u);
}

// A query on a large mesh is stopped by the client (cancel) and by its deadline; the worker
// must be free again long before the full computation would have ended.
class ServiceStopTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ServerOptions options;
    options.workers = 1;
    server_ = StartTestServer(options);
    ASSERT_NE(server_, nullptr);
    client_ = ConnectTo(*server_);
    absl::StatusOr<v1::MeshInfo> info = client_->UploadMesh(MakeHoledGrid(700));
    ASSERT_TRUE(info.ok()) << info.status();
    request_.mesh_id = info->mesh_id();
    request_.method = DistanceMethod::kOpenBoundary;
    // The first open-boundary query builds the holes' crossing tables (tested on its own below);
    // the queries the tests stop come after it.
    request_.sources = {SurfacePoint::AtVertex(0)};
    absl::StatusOr<RemoteDistanceResult> first = client_->ComputeDistance(request_);
    ASSERT_TRUE(first.ok()) << first.status();
    std::printf("first open-boundary computation (crossing tables built): %.0f ms\n",
                first->compute_ms);
    // How long a full computation takes here (the reference cache is keyed by sources, so
    // each query below uses its own source and marches from scratch).
    request_.sources = {SurfacePoint::AtVertex(1)};
    absl::StatusOr<RemoteDistanceResult> full = client_->ComputeDistance(request_);
    ASSERT_TRUE(full.ok()) << full.status();
    full_ms_ = full->compute_ms;
    std::printf("full open-boundary computation: %.0f ms\n", full_ms_);
    ASSERT_GT(full_ms_, 200) << "the mesh is too small to observe a prompt stop";
  }

  // Bytes the process holds from malloc (every arena, mmapped chunks included).
  static std::size_t HeapBytesInUse() {
    const struct mallinfo2 info = mallinfo2();
    return info.uordblks + info.hblkhd;
  }

  // HeapBytesInUse once it has stopped moving: a call's reactor (with its last chunk) is
  // destroyed on a gRPC thread shortly after the client has the call's status.
  static std::size_t SettledHeapBytesInUse() {
    std::size_t previous = HeapBytesInUse();
    for (int i = 0; i < 100; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
      const std::size_t now = HeapBytesInUse();
      if (std::max(now, previous) - std::min(now, previous) < (std::size_t{64} << 10)) return now;
      previous = now;
    }
    return previous;
  }

  // Milliseconds from `since` until no task is queued or running on the workers.
  double MillisecondsUntilIdle(Clock::time_point since) {
    while (server_->tasks_in_flight() != 0) {
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
    return 1000 * SecondsSince(since);
  }

  std::unique_ptr<GeodesicServer> server_;
  std::unique_ptr<GeodesicClient> client_;
  RemoteDistanceRequest request_;
  double full_ms_ = 0;
};

// Cancelled at four points of the march (twice in the reference FMM, twice in the open-boundary
// re-march), the worker is idle within 50 ms of the cancel, and the heap bytes the march
// allocated are freed: the process's heap returns to its level before the query, up to what the
// reference cache legitimately kept (a reference field completed before the cancel).
TEST_F(ServiceStopTest, ACancelledQueryStopsWithin50msAndFreesItsWorkspace) {
  constexpr double kStopBoundMs = 50;
  // The re-march holds the reference field, its own field, the chord bound and its front: about
  // twice the reference FMM's workspace (measured 22 MB against 11 MB on this mesh). Crossing
  // this level tells the test the re-march has begun, whatever the machine's speed.
  constexpr std::size_t kReMarchHeapBytes = std::size_t{16} << 20;
  // The reference FMM's workspace (11 MB): past this level its march has begun. Waiting for it,
  // rather than for the task alone, keeps the first point inside the march when a loaded
  // machine starts the worker late.
  constexpr std::size_t kMarchHeapBytes = std::size_t{4} << 20;
  struct CancelPoint {
    const char* where;
    bool in_re_march;   // wait for the re-march to begin first
    double delay_frac;  // then wait this fraction of a full run
  };
  const CancelPoint points[] = {{"at the start of the reference FMM", false, 0.01},
                                {"inside the reference FMM", false, 0.15},
                                {"at the start of the re-march", true, 0.02},
                                {"inside the re-march", true, 0.15}};
  VertexId source = 10;
  for (const CancelPoint& point : points) {
    SCOPED_TRACE(point.where);
    request_.sources = {SurfacePoint::AtVertex(source++)};  // not in the reference cache
    const std::size_t heap_before = SettledHeapBytesInUse();
    const std::size_t reference_bytes_before = server_->stats().reference_cache.bytes_used;
    client::CallCanceller canceller;
    client::CallOptions call;
    call.canceller = &canceller;
    Clock::time_point cancelled_at;
    std::size_t heap_at_cancel = 0;
    std::thread cancel_later([&] {
      while (server_->tasks_in_flight() == 0) std::this_thread::yield();
      const std::size_t begun = point.in_re_march ? kReMarchHeapBytes : kMarchHeapBytes;
      while (server_->tasks_in_flight() != 0 && HeapBytesInUse() < heap_before + begun) {
        std::this_thread::sleep_for(std::chrono::microseconds(100));
      }
      std::this_thread::sleep_for(
          std::chrono::microseconds(static_cast<int>(1000 * point.delay_frac * full_ms_)));
      heap_at_cancel = HeapBytesInUse();
      cancelled_at = Clock::now();
      canceller.Cancel();
    });
    const absl::Status status = client_->ComputeDistance(request_, call).status();
    cancel_later.join();
    EXPECT_EQ(status.code(), absl::StatusCode::kCancelled) << status;
    const double stop_ms = MillisecondsUntilIdle(cancelled_at);
    const std::size_t reference_kept =
        server_->stats().reference_cache.bytes_used - reference_bytes_before;
    const std::ptrdiff_t heap_left = static_cast<std::ptrdiff_t>(SettledHeapBytesInUse()) -
                                     static_cast<std::ptrdiff_t>(heap_before + reference_kept);
    std::printf(
        "cancel %s: worker free %.1f ms after the cancel (full run %.0f ms); heap +%.1f MB at "
        "the cancel, %+.2f MB left after it (reference cache kept %.1f MB)\n",
        point.where, stop_ms, full_ms_,
        (static_cast<double>(heap_at_cancel) - static_cast<double>(heap_before)) / 1e6,
        heap_left / 1e6, reference_kept / 1e6);
    EXPECT_LT(stop_ms, kStopBoundMs);
    EXPECT_GT(heap_at_cancel, heap_before + kMarchHeapBytes) << "the march's workspace";
    if (point.in_re_march) EXPECT_GT(heap_at_cancel, heap_before + kReMarchHeapBytes);
    EXPECT_LT(heap_left, std::ptrdiff_t{1} << 20) << "the march's workspace was not freed";
  }
}

TEST_F(ServiceStopTest, AnExpiredDeadlineStopsTheQuery) {
  request_.sources = {SurfacePoint::AtVertex(2)};
  client::CallOptions call;
  call.timeout = absl::Milliseconds(30);
  const Clock::time_point start = Clock::now();
  const absl::Status status = client_->ComputeDistance(request_, call).status();
  EXPECT_EQ(status.code(), absl::StatusCode::kDeadlineExceeded) << status;
  const double idle_ms = MillisecondsUntilIdle(start);
  std::printf("worker free %.1f ms after the call started, deadline 30 ms (full run %.0f ms)\n",
              idle_ms, full_ms_);
  EXPECT_LT(idle_ms, 30 + 50);
}

// A grid with 25 holes (5 x 5, each of about 270 rim vertices at n = 600), whose fills take a
// few times as long to build as one plain march over the grid.
TriangleMesh MakeGridWithManyHoles(int n) {
  const TriangleMesh grid = analytic::MakeGrid(n, n, 1.0);
  absl::StatusOr<analytic::SubMesh> holed = analytic::RemoveFacesWhere(grid, [](const Vec3& c) {
    const double x = std::fmod(c.x, 0.2) - 0.1, y = std::fmod(c.y, 0.2) - 0.1;
    return x * x + y * y < 0.06 * 0.06;
  });
  EXPECT_TRUE(holed.ok()) << holed.status();
  return std::move(holed->mesh);
}

// The first open-boundary query on a mesh builds its filled domain (the mesh with its holes
// filled, core/filled_domain.h). Cancelled while it does, the worker is free long before the
// build would have ended, and the next query builds the domain afresh and gets the right field.
TEST_F(ServiceStopTest, ACancelledFirstQueryStopsWhileBuildingTheFilledDomain) {
  // The worker must be free long before an uncancelled build would end: within this share of
  // that build, measured in the same run (the next query builds it), so a loaded machine slows
  // both sides alike. The build's last steps (the domain's mesh, then its stencils) cannot stop
  // half way; they take about as long as preparing the mesh, a small part of the build.
  constexpr double kStopShareOfBuild = 0.5;
  const TriangleMesh mesh = MakeGridWithManyHoles(600);
  const Clock::time_point prepare_start = Clock::now();
  std::shared_ptr<const PreparedMesh> local = PreparedMesh::Create(mesh);
  const double prepare_ms =
      std::chrono::duration<double, std::milli>(Clock::now() - prepare_start).count();
  absl::StatusOr<v1::MeshInfo> info = client_->UploadMesh(mesh);
  ASSERT_TRUE(info.ok()) << info.status();
  RemoteDistanceRequest request = request_;
  request.mesh_id = info->mesh_id();
  // The reference FMM comes first in the query; the domain is built right after it.
  request.method = DistanceMethod::kFastMarching;
  request.sources = {SurfacePoint::AtVertex(5)};
  absl::StatusOr<RemoteDistanceResult> reference = client_->ComputeDistance(request);
  ASSERT_TRUE(reference.ok()) << reference.status();
  request.method = DistanceMethod::kOpenBoundary;
  request.sources = {SurfacePoint::AtVertex(6)};  // not in the reference cache

  client::CallCanceller canceller;
  client::CallOptions call;
  call.canceller = &canceller;
  Clock::time_point cancelled_at;
  std::thread cancel_later([&] {
    while (server_->tasks_in_flight() == 0) std::this_thread::yield();
    std::this_thread::sleep_for(std::chrono::milliseconds(static_cast<int>(reference->compute_ms) +
                                                          20));  // into the domain's build
    cancelled_at = Clock::now();
    canceller.Cancel();
  });
  const absl::Status status = client_->ComputeDistance(request, call).status();
  cancel_later.join();
  EXPECT_EQ(status.code(), absl::StatusCode::kCancelled) << status;
  const double stop_ms = MillisecondsUntilIdle(cancelled_at);
  std::printf(
      "cancel in the domain build: worker free %.1f ms after the cancel (reference %.0f ms, "
      "preparing the mesh %.0f ms)\n",
      stop_ms, reference->compute_ms, prepare_ms);

  absl::StatusOr<RemoteDistanceResult> result = client_->ComputeDistance(request);
  ASSERT_TRUE(result.ok()) << result.status();
  const double build_ms = result->compute_ms - reference->compute_ms;
  std::printf("the next query, building the domain: %.0f ms\n", result->compute_ms);
  EXPECT_LT(stop_ms, kStopShareOfBuild * build_ms);
  EXPECT_TRUE(BitwiseEqual(result->distance, LocalCompute(*local, request).distance));
}

// A mesh deleted while a query on it runs: the query completes with the correct field, the mesh
// is gone for every later call, the cache stops counting its bytes at once, and its memory is
// released when the query ends (nothing, not even a reference field, keeps it alive).
TEST_F(ServiceStopTest, DeletingAMeshDuringAQueryLetsTheQueryFinishThenFreesTheMesh) {
  std::shared_ptr<const PreparedMesh> local = PreparedMesh::Create(MakeHoledGrid(700));
  request_.method = DistanceMethod::kFastMarching;
  request_.sources = {SurfacePoint::AtVertex(20)};  // not in the reference cache
  const std::vector<double> expected = LocalCompute(*local, request_).distance;
  const std::size_t mesh_bytes = server_->stats().mesh_cache_bytes;
  ASSERT_GT(mesh_bytes, std::size_t{50} << 20);
  const std::size_t heap_before = HeapBytesInUse();

  absl::StatusOr<RemoteDistanceResult> result;
  std::thread query([&] { result = client_->ComputeDistance(request_); });
  while (server_->tasks_in_flight() == 0) std::this_thread::yield();
  std::this_thread::sleep_for(std::chrono::milliseconds(50));  // well into the march
  ASSERT_EQ(server_->tasks_in_flight(), 1u) << "the query ended before the delete";
  absl::StatusOr<std::uint64_t> freed = client_->DeleteMesh(request_.mesh_id);
  ASSERT_TRUE(freed.ok()) << freed.status();
  EXPECT_EQ(*freed, mesh_bytes);
  EXPECT_EQ(server_->stats().mesh_cache_bytes, 0u);
  EXPECT_EQ(client_->GetMeshInfo(request_.mesh_id).status().code(), absl::StatusCode::kNotFound);
  RemoteDistanceRequest another = request_;
  another.sources = {SurfacePoint::AtVertex(21)};
  EXPECT_EQ(client_->ComputeDistance(another).status().code(), absl::StatusCode::kNotFound);
  const bool still_running = server_->tasks_in_flight() == 1;
  query.join();

  ASSERT_TRUE(result.ok()) << result.status();
  EXPECT_TRUE(still_running) << "the query ended before the NOT_FOUND checks";
  EXPECT_TRUE(BitwiseEqual(result->distance, expected));
  result = absl::UnknownError("released");  // drop the received field
  MillisecondsUntilIdle(Clock::now());
  EXPECT_EQ(server_->stats().reference_cache.entries, 0u)
      << "a field of the deleted mesh is cached";
  const std::size_t heap_after = HeapBytesInUse();
  std::printf("mesh %.1f MB; heap %.1f MB before the query, %.1f MB after it ended\n",
              mesh_bytes / 1e6, heap_before / 1e6, heap_after / 1e6);
  EXPECT_LT(heap_after + mesh_bytes * 9 / 10, heap_before) << "the mesh's memory was not released";
}

}  // namespace
}  // namespace geodesic::service
