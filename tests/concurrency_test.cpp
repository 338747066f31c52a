// Many queries at once on one shared mesh give exactly the results of running them one by one.
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <atomic>

#include "core/hole_punching.h"
#include "core/mesh_io.h"
#include "core/prepared_mesh.h"
#include "gtest/gtest.h"

namespace geodesic {
namespace {

struct Query {
  std::vector<SurfacePoint> sources;
  DistanceMethod method;
  double lambda;
};

TEST(ConcurrencyTest, EightConcurrentQueriesOnOneMeshEqualTheSerialResults) {
  absl::StatusOr<TriangleMesh> bunny = LoadMesh(GEODESIC_DATA_DIR "/bunny.obj");
  ASSERT_TRUE(bunny.ok()) << bunny.status();
  HolePunchOptions punch;
  punch.num_holes = 3;
  punch.seed = 4;
  absl::StatusOr<PunchedMesh> holed = PunchHoles(*bunny, punch);
  ASSERT_TRUE(holed.ok()) << holed.status();
  const std::shared_ptr<const PreparedMesh> mesh = PreparedMesh::Create(std::move(holed->mesh));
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

  // Eight worker threads, each query run several times so that they overlap.
  constexpr int kRepeats = 4;
  std::vector<DistanceResult> concurrent(queries.size() * kRepeats);
  std::atomic<int> running{0}, most_running{0};
  // Allow eight threads even on a machine with fewer cores.
  tbb::global_control allow_eight(tbb::global_control::max_allowed_parallelism, 8);
  tbb::task_arena arena(8);
  arena.execute([&] {
    tbb::parallel_for(std::size_t{0}, concurrent.size(), [&](std::size_t i) {
      const int now = ++running;
      int seen = most_running.load();
      while (now > seen && !most_running.compare_exchange_weak(seen, now)) {
      }
      concurrent[i] = run(queries[i % queries.size()]);
      --running;
    });
  });
  EXPECT_GE(most_running.load(), 4);  // the queries really overlapped
  for (std::size_t i = 0; i < concurrent.size(); ++i) {
    const DistanceResult& expected = serial[i % queries.size()];
    EXPECT_EQ(concurrent[i].distance, expected.distance) << "query " << i % queries.size();
    EXPECT_EQ(concurrent[i].shadow, expected.shadow);
    EXPECT_EQ(concurrent[i].corrected_count, expected.corrected_count);
  }
}

}  // namespace
}  // namespace geodesic
