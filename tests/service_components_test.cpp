// The server's building blocks without gRPC: content ids, the mesh LRU, the reference cache and
// the compute pool.
#include <atomic>
#include <chrono>
#include <limits>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "common/mesh_id.h"
#include "common/utf8.h"
#include "core/prepared_mesh.h"
#include "gtest/gtest.h"
#include "server/mesh_cache.h"
#include "server/reference_cache.h"
#include "server/result_budget.h"
#include "server/worker_pool.h"
#include "tests/analytic_meshes.h"

namespace geodesic::service {
namespace {

TEST(Utf8Test, AcceptsWellFormedTextAndRejectsEveryMalformedKind) {
  for (const std::string_view good :
       {"", "plain ascii", "caf\xc3\xa9", "\xe2\x82\xac", "\xf0\x9f\x98\x80", "\xf4\x8f\xbf\xbf"}) {
    EXPECT_TRUE(IsValidUtf8(good)) << good;
  }
  for (const std::string_view bad : {
           "\xff",              // no code point starts so
           "\x80",              // a lone continuation byte
           "caf\xc3",           // cut short
           "\xc3(",             // a lead byte without its continuation
           "\xc0\xaf",          // overlong '/'
           "\xe0\x80\xaf",      // overlong, three bytes
           "\xed\xa0\x80",      // a surrogate (U+D800)
           "\xf4\x90\x80\x80",  // past U+10FFFF
       }) {
    EXPECT_FALSE(IsValidUtf8(bad)) << testing::PrintToString(std::string(bad));
  }
}

TEST(MeshIdTest, IsContentDerivedAndWellFormed) {
  const TriangleMesh a = analytic::MakeGrid(4, 4, 1.0);
  const TriangleMesh b = analytic::MakeGrid(4, 4, 1.0);
  const TriangleMesh c = analytic::MakeGrid(4, 4, 2.0);  // same connectivity, other positions
  const TriangleMesh d = analytic::MakeGrid(4, 5, 1.0);
  const MeshId id = MeshId::Of(a);
  EXPECT_TRUE(MeshId::IsWellFormed(id.str())) << id.str();
  EXPECT_EQ(id, MeshId::Of(b));
  EXPECT_NE(id, MeshId::Of(c));
  EXPECT_NE(id, MeshId::Of(d));
  // From the raw arrays, before validation: the same id.
  std::vector<double> coordinates;
  for (const Vec3& p : a.positions()) coordinates.insert(coordinates.end(), {p.x, p.y, p.z});
  std::vector<std::uint32_t> indices;
  for (const Triangle& t : a.triangles()) indices.insert(indices.end(), t.begin(), t.end());
  EXPECT_EQ(MeshId::OfArrays(coordinates, indices), id);
  EXPECT_EQ(MeshId::OfArrays(a.positions(), a.triangles()), id);
  EXPECT_FALSE(MeshId::IsWellFormed(""));
  EXPECT_FALSE(MeshId::IsWellFormed(id.str().substr(1)));
  EXPECT_FALSE(MeshId::IsWellFormed(std::string(32, 'G')));
  // Parsing is the one way from text to an id, and it checks the format.
  absl::StatusOr<MeshId> parsed = MeshId::Parse(id.str());
  ASSERT_TRUE(parsed.ok()) << parsed.status();
  EXPECT_EQ(*parsed, id);
  EXPECT_EQ(MeshId::Parse("").status().message(), "mesh_id is empty");
  EXPECT_EQ(MeshId::Parse(std::string(32, 'G'), "--mesh-id").status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_NE(MeshId::Parse(std::string(32, 'G'), "--mesh-id").status().message().find("--mesh-id"),
            std::string::npos);
}

std::shared_ptr<const PreparedMesh> Prepared(int n) {
  return PreparedMesh::Create(analytic::MakeGrid(n, n, 1.0));
}

// The cache keys meshes by id; the tests name them by the grid they hold.
MeshId IdOf(const std::shared_ptr<const PreparedMesh>& mesh) { return MeshId::Of(mesh->mesh()); }

TEST(MeshCacheTest, EvictsLeastRecentlyUsedWithinBudget) {
  const auto a = Prepared(10), b = Prepared(11), c = Prepared(12);
  const std::size_t budget = a->memory_bytes() + b->memory_bytes() + c->memory_bytes() / 2;
  MeshCache cache(budget);
  ASSERT_TRUE(cache.Insert(IdOf(a), "", a).ok());
  ASSERT_TRUE(cache.Insert(IdOf(b), "", b).ok());
  ASSERT_NE(cache.Find(IdOf(a)), nullptr);  // a is now the most recent, b the least
  absl::StatusOr<MeshCache::InsertResult> inserted = cache.Insert(IdOf(c), "", c);
  ASSERT_TRUE(inserted.ok()) << inserted.status();
  EXPECT_TRUE(inserted->inserted);
  EXPECT_EQ(inserted->evicted_ids, std::vector<MeshId>{IdOf(b)});
  EXPECT_EQ(cache.Find(IdOf(b)), nullptr);
  EXPECT_NE(cache.Find(IdOf(a)), nullptr);
  EXPECT_LE(cache.bytes_used(), budget);
  EXPECT_EQ(cache.bytes_used(), a->memory_bytes() + c->memory_bytes());
}

TEST(MeshCacheTest, NeverEvictsAMeshInUse) {
  const auto a = Prepared(10), b = Prepared(11);
  MeshCache cache(a->memory_bytes() + b->memory_bytes() / 2);
  ASSERT_TRUE(cache.Insert(IdOf(a), "", a).ok());
  std::shared_ptr<const CachedMesh> in_use = cache.Find(IdOf(a));  // a running query holds it
  absl::StatusOr<MeshCache::InsertResult> rejected = cache.Insert(IdOf(b), "", b);
  EXPECT_EQ(rejected.status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_NE(cache.Find(IdOf(a)), nullptr);
  in_use.reset();
  absl::StatusOr<MeshCache::InsertResult> accepted = cache.Insert(IdOf(b), "", b);
  ASSERT_TRUE(accepted.ok()) << accepted.status();
  EXPECT_EQ(accepted->evicted_ids, std::vector<MeshId>{IdOf(a)});
}

TEST(MeshCacheTest, RejectsAMeshLargerThanTheBudgetAndKeepsTheFirstName) {
  const auto a = Prepared(10);
  MeshCache small(a->memory_bytes() - 1);
  EXPECT_EQ(small.Insert(IdOf(a), "", a).status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_EQ(small.size(), 0u);

  MeshCache cache(a->memory_bytes() + 2 * std::string("first").size());
  ASSERT_TRUE(cache.Insert(IdOf(a), "first", a).ok());
  absl::StatusOr<MeshCache::InsertResult> again = cache.Insert(IdOf(a), "second", a);
  ASSERT_TRUE(again.ok());
  EXPECT_FALSE(again->inserted);
  EXPECT_EQ(again->entry->name, "first");
  EXPECT_EQ(cache.size(), 1u);
  EXPECT_EQ(cache.bytes_used(), a->memory_bytes() + 10);
  EXPECT_EQ(cache.Erase(IdOf(a)), a->memory_bytes() + 10);
  EXPECT_EQ(cache.Erase(IdOf(a)), std::nullopt);
  EXPECT_EQ(cache.bytes_used(), 0u);
}

// A mesh's name is held with it (in the entry and in its info), so it counts in the budget: a
// long name can make a mesh not fit, and evicts like mesh bytes. Before, 40 tiny meshes with
// 8 MiB names reached 1.06 GB with a 1 MiB budget.
TEST(MeshCacheTest, NamesCountInTheBudget) {
  const auto a = Prepared(10);
  const std::string name(1000, 'n');
  MeshCache tight(a->memory_bytes() + 2 * name.size() - 1);
  EXPECT_EQ(tight.Insert(IdOf(a), name, a).status().code(), absl::StatusCode::kResourceExhausted);
  MeshCache cache(a->memory_bytes() + 2 * name.size());
  absl::StatusOr<MeshCache::InsertResult> inserted = cache.Insert(IdOf(a), name, a);
  ASSERT_TRUE(inserted.ok()) << inserted.status();
  EXPECT_EQ(cache.bytes_used(), a->memory_bytes() + 2 * name.size());
  EXPECT_EQ(inserted->entry->info.memory_bytes, cache.bytes_used());
}

TEST(ReferenceKeyTest, IgnoresSourceOrderAndRepetitionButNotLimitsOrMesh) {
  const std::vector<SurfacePoint> ab = {SurfacePoint::AtVertex(3),
                                        SurfacePoint::InFace(2, {0.2, 0.3, 0.5})};
  const std::vector<SurfacePoint> ba_a = {SurfacePoint::InFace(2, {0.2, 0.3, 0.5}),
                                          SurfacePoint::AtVertex(3), SurfacePoint::AtVertex(3)};
  const std::vector<SurfacePoint> other_point = {SurfacePoint::AtVertex(3),
                                                 SurfacePoint::InFace(2, {0.3, 0.2, 0.5})};
  EXPECT_EQ(MakeReferenceKey("m", ab, kInfinity), MakeReferenceKey("m", ba_a, kInfinity));
  EXPECT_NE(MakeReferenceKey("m", ab, kInfinity), MakeReferenceKey("m", other_point, kInfinity));
  EXPECT_NE(MakeReferenceKey("m", ab, kInfinity), MakeReferenceKey("m", ab, 2.0));
  EXPECT_NE(MakeReferenceKey("m", ab, kInfinity), MakeReferenceKey("n", ab, kInfinity));
  // A vertex and a face point with the same index are different sources.
  EXPECT_NE(MakeReferenceKey("m", std::vector{SurfacePoint::AtVertex(2)}, kInfinity),
            MakeReferenceKey("m", std::vector{SurfacePoint::InFace(2, {1, 0, 0})}, kInfinity));
}

std::shared_ptr<const DistanceField> FieldOfSize(std::size_t n) {
  auto field = std::make_shared<DistanceField>();
  field->distance.assign(n, 1.0);
  return field;
}

TEST(ReferenceFieldCacheTest, CountsHitsAndEvictsWithinItsBudget) {
  const std::size_t one = FieldOfSize(1000)->memory_bytes();
  ReferenceFieldCache cache(2 * one + one / 2);
  const auto key = [](const char* mesh, VertexId v) {
    return MakeReferenceKey(mesh, std::vector{SurfacePoint::AtVertex(v)}, kInfinity);
  };
  EXPECT_EQ(cache.Find(key("m", 0)), nullptr);
  cache.Insert(key("m", 0), FieldOfSize(1000));
  cache.Insert(key("m", 1), FieldOfSize(1000));
  EXPECT_NE(cache.Find(key("m", 0)), nullptr);  // 1 is now the least recent
  cache.Insert(key("n", 2), FieldOfSize(1000));
  EXPECT_EQ(cache.Find(key("m", 1)), nullptr);
  EXPECT_NE(cache.Find(key("m", 0)), nullptr);
  ReferenceCacheStats stats = cache.stats();
  EXPECT_EQ(stats.hits, 2u);
  EXPECT_EQ(stats.misses, 2u);
  EXPECT_EQ(stats.entries, 2u);
  EXPECT_LE(stats.bytes_used, stats.budget_bytes);

  cache.EraseMesh("m");
  EXPECT_EQ(cache.Find(key("m", 0)), nullptr);
  EXPECT_NE(cache.Find(key("n", 2)), nullptr);
  EXPECT_EQ(cache.stats().entries, 1u);

  cache.Insert(key("n", 3), FieldOfSize(100000));  // larger than the whole budget: not stored
  EXPECT_EQ(cache.Find(key("n", 3)), nullptr);
  EXPECT_NE(cache.Find(key("n", 2)), nullptr);
}

TEST(ResultBudgetTest, HoldsUpToItsLimitAndReturnsWhatAHoldReleases) {
  ResultBudget budget(1000);
  absl::StatusOr<ResultBudget::Hold> a = budget.TryHold(600);
  ASSERT_TRUE(a.ok()) << a.status();
  absl::StatusOr<ResultBudget::Hold> b = budget.TryHold(400);
  ASSERT_TRUE(b.ok()) << b.status();
  EXPECT_EQ(budget.bytes_held(), 1000u);
  absl::StatusOr<ResultBudget::Hold> c = budget.TryHold(1);
  ASSERT_EQ(c.status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_NE(c.status().message().find("--max-result-bytes"), std::string_view::npos);
  // Larger than the whole budget, and large enough to overflow a sum.
  EXPECT_FALSE(budget.TryHold(std::numeric_limits<std::size_t>::max()).ok());

  ResultBudget::Hold moved = *std::move(a);
  EXPECT_EQ(budget.bytes_held(), 1000u);  // a move keeps the bytes held, once
  moved = ResultBudget::Hold();
  EXPECT_EQ(budget.bytes_held(), 400u);
  { ResultBudget::Hold released = *std::move(b); }
  EXPECT_EQ(budget.bytes_held(), 0u);
  EXPECT_TRUE(budget.TryHold(1000).ok());
  EXPECT_EQ(budget.bytes_held(), 0u);  // the hold was a temporary
}

TEST(WorkerPoolTest, RunsAsManyTasksAtOnceAsItHasThreads) {
  // Each task waits until `kThreads` tasks are running together; with fewer real threads the
  // barrier is never reached and the tasks time out.
  constexpr int kThreads = 2;
  for (int round = 0; round < 3; ++round) {
    WorkerPool pool(kThreads);
    std::atomic<int> running{0};
    std::atomic<int> met{0};
    for (int i = 0; i < kThreads; ++i) {
      pool.Submit([&] {
        ++running;
        const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(10);
        while (running.load() < kThreads && std::chrono::steady_clock::now() < give_up) {
          std::this_thread::yield();
        }
        if (running.load() == kThreads) ++met;
      });
    }
    pool.WaitIdle();
    EXPECT_EQ(met.load(), kThreads) << "round " << round;
    EXPECT_EQ(pool.in_flight(), 0u);
  }
}

TEST(WorkerPoolTest, CountsTheThreadsNoTaskIsUsingOrAwaiting) {
  WorkerPool pool(2);
  EXPECT_EQ(pool.idle_threads(), 2);
  std::atomic<bool> release{false};
  std::atomic<int> started{0};
  auto blocker = [&] {
    ++started;
    while (!release.load()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  };
  pool.Submit(blocker);
  EXPECT_EQ(pool.idle_threads(), 1);  // counted from submission, running or not
  pool.Submit(blocker);
  pool.Submit(blocker);  // queued behind the two running ones
  EXPECT_EQ(pool.idle_threads(), 0);
  release = true;
  pool.WaitIdle();
  EXPECT_EQ(started.load(), 3);
  EXPECT_EQ(pool.idle_threads(), 2);
}

TEST(WorkerPoolTest, NeverRunsMoreTasksThanThreads) {
  WorkerPool pool(1);
  std::atomic<int> running{0};
  std::atomic<int> max_running{0};
  for (int i = 0; i < 8; ++i) {
    pool.Submit([&] {
      const int now = ++running;
      int seen = max_running.load();
      while (now > seen && !max_running.compare_exchange_weak(seen, now)) {
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
      --running;
    });
  }
  pool.WaitIdle();
  EXPECT_EQ(max_running.load(), 1);
}

}  // namespace
}  // namespace geodesic::service
