// The one owner of the server's meshes: the memory cache of prepared meshes, the cache of their
// reference fields, the durable store and the single-flight read-back of evicted meshes. Every
// rule of a mesh's lifecycle is here: a mesh is durable before it is usable, and a mesh and its
// cached reference fields die together (eviction and deletion alike).
//
// Transport-free: the gRPC reactors parse a request, call the repository (on a worker for
// anything that may read a file or march), and stream what it returns.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <future>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "common/mesh_id.h"
#include "common/mesh_info.h"
#include "core/distance_query.h"
#include "core/execution_context.h"
#include "core/prepared_mesh.h"
#include "server/mesh_cache.h"
#include "server/mesh_store.h"
#include "server/reference_cache.h"
#include "server/result_budget.h"

namespace geodesic::service {

// What loading the store at start-up found.
struct StoreLoadReport {
  std::size_t loaded = 0;   // meshes read, validated, prepared and listed
  std::size_t skipped = 0;  // files that were not (each with one log line)
  std::size_t temp_files_removed = 0;
  double ms = 0;
};

// A distance query's answer, with how the repository came by it.
struct DistanceOutcome {
  DistanceAnswer answer;         // at the targets, when the query had some
  std::size_t num_vertices = 0;  // the mesh's
  bool reference_cache_hit = false;
  double compute_ms = 0;
  // The answer's bytes in the service's result budget, while a call holds it to stream it
  // (set by the caller that keeps it, see ComputeParsed; empty otherwise).
  ResultBudget::Hold held;
};

class MeshRepository {
 public:
  // `store` may be null (memory only); otherwise it must outlive the repository.
  MeshRepository(std::size_t cache_bytes, std::size_t reference_cache_bytes, MeshStore* store);

  // Where a mesh is, decided without reading a file (so callable on a gRPC thread): `cached`
  // when it is in memory, null when it was evicted and the store still holds it.
  struct Location {
    MeshId id;
    std::shared_ptr<const CachedMesh> cached;
  };
  // InvalidArgument for a malformed id, NotFound for an unknown one.
  absl::StatusOr<Location> Locate(std::string_view mesh_id);

  // The located mesh, read back from the store when it was evicted (may take seconds: call on
  // a worker). Concurrent calls for the same evicted mesh share one read. Takes the location
  // by value so that the caller's copy no longer pins the mesh in memory.
  absl::StatusOr<std::shared_ptr<const CachedMesh>> Get(Location location);

  // The mesh when the repository holds it already (in memory, or in the store: then it is read
  // back, which is cheaper than writing it again); null otherwise. On a worker.
  std::shared_ptr<const CachedMesh> FindStored(const MeshId& id);

  struct PutResult {
    std::shared_ptr<const CachedMesh> entry;
    bool inserted = false;  // false: the id was present and the stored entry is returned
    double store_ms = 0;    // the durable write
  };
  // Stores a prepared mesh: durably first (when there is a store), then in memory. Unavailable
  // when the write fails; ResourceExhausted when the cache cannot make room (then a file this
  // call wrote is removed again: the mesh was not acknowledged).
  absl::StatusOr<PutResult> Put(const MeshId& id, const std::string& name,
                                std::shared_ptr<const PreparedMesh> mesh);

  // The mesh's summary, from memory or the store's record (no file is read), except for a mesh
  // of a shared store that another server stored: that one is read back (see InfoNeedsRead).
  absl::StatusOr<MeshInfo> Info(std::string_view mesh_id);
  // Whether Info must read a file for this mesh (then call it on a worker).
  bool InfoNeedsRead(std::string_view mesh_id);
  // Every mesh: those in memory, most recently used first, then those only in the store, in id
  // order.
  std::vector<MeshInfo> List() const;
  // A page of List in id order: at most `page_size` (> 0) meshes whose id is greater than
  // `after` (nullopt: from the first). `more` tells whether meshes follow the page.
  struct Page {
    std::vector<MeshInfo> meshes;
    bool more = false;
  };
  Page ListPage(std::size_t page_size, const std::optional<MeshId>& after) const;
  // Removes the mesh from memory, its reference fields and its file. Returns the bytes freed in
  // memory; NotFound when neither memory nor the store held it. In a shared store the other
  // servers drop their cached copies at their next call that names the mesh (FindCached).
  absl::StatusOr<std::size_t> Erase(std::string_view mesh_id);

  // Answers a query on a mesh the caller holds, taking the reference field from the reference
  // cache or computing (and caching) it. On a worker; `execution`'s cancel hook is polled by the
  // marches. With `targets`, the answer is at the targets only (core/distance_query.h); a
  // reference the cache does not hold is then marched only as far as the targets need where
  // that is exact (TargetStopVertices), and such a partial reference is not cached.
  absl::StatusOr<DistanceOutcome> Compute(const CachedMesh& mesh,
                                          std::span<const SurfacePoint> sources,
                                          const DistanceOptions& options,
                                          const ExecutionContext& execution,
                                          std::span<const SurfacePoint> targets = {});

  // Reads every mesh of the store into memory (past the cache budget the least recently loaded
  // stay on disk only). Each file that cannot be loaded goes to `on_skip` (file, reason).
  StoreLoadReport LoadStore(
      const std::function<void(const std::string& file, const std::string& reason)>& on_skip);

  bool has_store() const { return store_ != nullptr; }
  std::size_t size() const { return meshes_.size(); }
  std::size_t bytes_used() const { return meshes_.bytes_used(); }
  std::size_t budget_bytes() const { return meshes_.budget_bytes(); }
  std::uint64_t store_reloads() const { return store_reloads_.load(); }
  ReferenceCacheStats reference_cache_stats() const { return references_.stats(); }
  MeshCacheCounters mesh_cache_counters() const { return meshes_.counters(); }
  // All zero without a store.
  MeshStoreCounters store_counters() const {
    return store_ != nullptr ? store_->counters() : MeshStoreCounters{};
  }

 private:
  using Reloaded = absl::StatusOr<std::shared_ptr<const CachedMesh>>;

  // The cached mesh; in a shared store only while its file is there (else it is dropped).
  std::shared_ptr<const CachedMesh> FindCached(const MeshId& id);
  absl::StatusOr<MeshCache::InsertResult> Insert(const MeshId& id, const std::string& name,
                                                 std::shared_ptr<const PreparedMesh> mesh);
  Reloaded ReloadFromStore(const MeshId& id);
  Reloaded ReadBackAndPrepare(const MeshId& id);

  MeshCache meshes_;
  ReferenceFieldCache references_;
  MeshStore* const store_;
  std::atomic<std::uint64_t> store_reloads_{0};
  // Meshes being read back from the store, by id: a call that needs one of them waits for that
  // read instead of repeating it.
  std::mutex reloads_mutex_;
  std::map<MeshId, std::shared_future<Reloaded>> reloads_;
};

}  // namespace geodesic::service
