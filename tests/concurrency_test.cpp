// Many queries at once on one shared mesh give exactly the results of running them one by one.
//
// The threads are plain std::threads, joined before the results are compared: ThreadSanitizer
// sees their start and join, so under `scripts/sanitize.sh thread` any report here is about the
// shared PreparedMesh itself. (A TBB parallel_for would hand the work over inside Debian's
// uninstrumented libtbb, which TSan cannot see, and report that hand-over instead.)
#include <atomic>
#include <chrono>
#include <functional>
#include <thread>
#include <vector>

#include "absl/strings/str_cat.h"
#include "core/hole_punching.h"
#include "core/mesh_io.h"
#include "core/open_boundary_fmm.h"
#include "core/parallel_for.h"
#include "core/prepared_mesh.h"
#include "gtest/gtest.h"

namespace geodesic {
namespace {

struct Query {
  std::vector<SurfacePoint> sources;
  DistanceMethod method;
  double lambda;
};

// Runs body(t) on `threads` std::threads that start together, so the overlap does not depend on
// how fast threads are created, and joins them.
void RunStartingTogether(int threads, const std::function<void(int)>& body) {
  std::atomic<int> started{0};
  std::vector<std::thread> running;
  for (int t = 0; t < threads; ++t) {
    running.emplace_back([&, t] {
      ++started;
      while (started.load() < threads) std::this_thread::yield();
      body(t);
    });
  }
  for (std::thread& thread : running) thread.join();
}

// The bundled bunny with three holes punched (seed 4).
absl::StatusOr<TriangleMesh> HoledBunny() {
  absl::StatusOr<TriangleMesh> bunny = LoadMesh(GEODESIC_DATA_DIR "/bunny.obj");
  if (!bunny.ok()) return bunny.status();
  HolePunchOptions punch;
  punch.num_holes = 3;
  punch.seed = 4;
  absl::StatusOr<PunchedMesh> holed = PunchHoles(*bunny, punch);
  if (!holed.ok()) return holed.status();
  return std::move(holed->mesh);
}

TEST(ConcurrencyTest, EightConcurrentQueriesOnOneMeshEqualTheSerialResults) {
  const absl::StatusOr<TriangleMesh> holed = HoledBunny();
  ASSERT_TRUE(holed.ok()) << holed.status();
  const std::shared_ptr<const PreparedMesh> mesh = PreparedMesh::Create(*holed);
  const std::size_t nv = mesh->mesh().num_vertices();

  std::vector<Query> queries;
  for (int i = 0; i < 8; ++i) {
    Query q;
    q.sources.push_back(SurfacePoint::AtVertex(static_cast<VertexId>((i * 1777) % nv)));
    if (i % 3 == 0)
      q.sources.push_back(SurfacePoint::InFace(static_cast<FaceId>(i * 31), {0.2, 0.3, 0.5}));
    q.method = i % 2 == 0 ? DistanceMethod::kOpenBoundary : DistanceMethod::kFastMarching;
    q.lambda = 0.125 * i;
    queries.push_back(std::move(q));
  }
  auto run = [&](const Query& q) {
    DistanceQuery query;
    query.sources = q.sources;
    query.method = q.method;
    query.lambda = q.lambda;
    absl::StatusOr<DistanceResult> result = mesh->Compute(query);
    EXPECT_TRUE(result.ok()) << result.status();
    return result.ok() ? *std::move(result) : DistanceResult{};
  };
  std::vector<DistanceResult> serial;
  for (const Query& q : queries) serial.push_back(run(q));

  // Eight threads of four queries each, every query run by four threads at once, all on the
  // one mesh.
  constexpr int kThreads = 8;
  constexpr int kRepeats = 4;
  const std::size_t per_thread = queries.size() * kRepeats / kThreads;
  std::vector<DistanceResult> concurrent(per_thread * kThreads);
  std::atomic<int> running{0}, most_running{0};
  RunStartingTogether(kThreads, [&](int t) {
    for (std::size_t k = 0; k < per_thread; ++k) {
      const std::size_t i = static_cast<std::size_t>(t) * per_thread + k;
      const int now = ++running;
      int seen = most_running.load();
      while (now > seen && !most_running.compare_exchange_weak(seen, now)) {
      }
      concurrent[i] = run(queries[i % queries.size()]);
      --running;
    }
  });
  EXPECT_GE(most_running.load(), 4);  // the queries really overlapped
  for (std::size_t i = 0; i < concurrent.size(); ++i) {
    const DistanceResult& expected = serial[i % queries.size()];
    EXPECT_EQ(concurrent[i].distance, expected.distance) << "query " << i % queries.size();
    EXPECT_EQ(concurrent[i].shadow, expected.shadow);
    EXPECT_EQ(concurrent[i].corrected_count, expected.corrected_count);
  }
}

TEST(ConcurrencyTest, ConcurrentFirstQueriesShareOneTableBuild) {
  // Every thread's first query needs the crossing tables, which none has built yet: they wait
  // for one build and all see the same tables.
  const absl::StatusOr<TriangleMesh> holed = HoledBunny();
  ASSERT_TRUE(holed.ok()) << holed.status();
  const std::shared_ptr<const PreparedMesh> serial_mesh = PreparedMesh::Create(*holed);
  const std::shared_ptr<const PreparedMesh> mesh = PreparedMesh::Create(*holed);
  const SurfacePoint source = SurfacePoint::AtVertex(1777);
  DistanceQuery query;
  query.sources = {&source, 1};
  const absl::StatusOr<DistanceResult> expected = serial_mesh->Compute(query);
  ASSERT_TRUE(expected.ok()) << expected.status();
  ASSERT_GT(expected->corrected_count, 0u);

  constexpr int kThreads = 8;
  std::vector<absl::StatusOr<DistanceResult>> results(kThreads);
  RunStartingTogether(kThreads, [&](int t) { results[t] = mesh->Compute(query); });
  for (int t = 0; t < kThreads; ++t) {
    ASSERT_TRUE(results[t].ok()) << results[t].status();
    EXPECT_EQ(results[t]->distance, expected->distance) << "thread " << t;
  }
}

TEST(ConcurrencyTest, CrossingTablesBuiltOnOneOrFourThreadsGiveTheSameFields) {
  // The tables of all three holes are built by the first query, side by side and with their
  // marches shared out; the fields must not depend on how.
  const absl::StatusOr<TriangleMesh> holed = HoledBunny();
  ASSERT_TRUE(holed.ok()) << holed.status();
  const std::shared_ptr<const PreparedMesh> one = PreparedMesh::Create(*holed);
  const std::shared_ptr<const PreparedMesh> four = PreparedMesh::Create(*holed);
  OpenBoundaryOptions serial, parallel;
  serial.execution.threads = 1;
  parallel.execution.threads = 4;
  ASSERT_TRUE(one->open_boundary().BuildHoleTables(serial).ok());
  std::size_t corrected = 0;
  for (VertexId v : {VertexId{1777}, VertexId{42}, VertexId{9000}}) {
    const SurfacePoint source = SurfacePoint::AtVertex(v);
    const absl::StatusOr<OpenBoundaryField> a = one->open_boundary().Compute({&source, 1}, serial);
    // The first of these queries builds the tables of every hole its shadow reaches.
    const absl::StatusOr<OpenBoundaryField> b =
        four->open_boundary().Compute({&source, 1}, parallel);
    ASSERT_TRUE(a.ok() && b.ok());
    EXPECT_EQ(a->distance, b->distance) << "source " << v;
    corrected += a->corrected_count;
  }
  EXPECT_GT(corrected, 0u);
  // And the tables the queries did not build: built up front on four threads, the same.
  ASSERT_TRUE(four->open_boundary().BuildHoleTables(parallel).ok());
  const SurfacePoint source = SurfacePoint::AtVertex(5000);
  const absl::StatusOr<OpenBoundaryField> a = one->open_boundary().Compute({&source, 1}, serial);
  const absl::StatusOr<OpenBoundaryField> b = four->open_boundary().Compute({&source, 1}, parallel);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->distance, b->distance);
}

TEST(ParallelForTest, RunsEveryItemOnceOnAnyThreadCount) {
  for (int threads : {0, 1, 2, 7}) {
    std::vector<std::atomic<int>> runs(100);
    const absl::Status status = ParallelFor(runs.size(), threads, [&](std::size_t i) {
      ++runs[i];
      return absl::OkStatus();
    });
    EXPECT_TRUE(status.ok()) << status;
    for (std::size_t i = 0; i < runs.size(); ++i) EXPECT_EQ(runs[i].load(), 1) << i;
  }
  EXPECT_TRUE(ParallelFor(0, 4, [](std::size_t) { return absl::InternalError("no item"); }).ok());
}

TEST(ParallelForTest, ReturnsTheLowestFailedItemsErrorAndSkipsTheRest) {
  for (int threads : {1, 3}) {
    std::atomic<int> started{0};
    const absl::Status status = ParallelFor(1000, threads, [&](std::size_t i) {
      ++started;
      if (i == 5 || i == 6) return absl::InvalidArgumentError(absl::StrCat("item ", i));
      // The items after the failures take a while, so that the other threads cannot run through
      // all of them while the failing one waits for a core (with instant items they did, once,
      // on a loaded machine): all 1000 would take them over half a second.
      if (i > 6) std::this_thread::sleep_for(std::chrono::milliseconds(2));
      return absl::OkStatus();
    });
    EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
    // Both may have failed before either saw the other; the lower one is reported.
    EXPECT_EQ(status.message(), "item 5");
    // Items after a failure are not started: on one thread none after item 5.
    if (threads == 1) {
      EXPECT_EQ(started.load(), 6);
    } else {
      EXPECT_LT(started.load(), 1000);
    }
  }
}

TEST(ParallelForTest, ThreadCountsResolve) {
  EXPECT_GE(ResolveThreadCount(0), 1);
  EXPECT_EQ(ResolveThreadCount(1), 1);
  EXPECT_EQ(ResolveThreadCount(-3), 1);
  EXPECT_EQ(ResolveThreadCount(6), 6);
}

}  // namespace
}  // namespace geodesic
