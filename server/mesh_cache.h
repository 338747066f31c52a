// The server's store of prepared meshes: LRU under a byte budget, never evicting a mesh that a
// running request holds.
#pragma once

#include <cstddef>
#include <cstdint>
#include <list>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "absl/status/statusor.h"
#include "common/mesh_id.h"
#include "common/mesh_info.h"
#include "core/prepared_mesh.h"

namespace geodesic::service {

// One stored mesh. Immutable once built; requests hold a shared_ptr to it for as long as they
// run, which is what keeps it from being evicted.
struct CachedMesh {
  MeshId id;
  std::string name;
  std::shared_ptr<const PreparedMesh> mesh;
  std::size_t bytes = 0;  // mesh->memory_bytes()
  MeshInfo info;          // filled once at insertion
};

// Lookups and evictions since the cache was made (the metrics endpoint's counters).
struct MeshCacheCounters {
  std::uint64_t hits = 0;       // Find calls that found the mesh in memory
  std::uint64_t misses = 0;     // Find calls that did not (evicted, never uploaded, deleted)
  std::uint64_t evictions = 0;  // meshes Insert evicted to make room
};

class MeshCache {
 public:
  explicit MeshCache(std::size_t budget_bytes) : budget_bytes_(budget_bytes) {}

  struct InsertResult {
    std::shared_ptr<const CachedMesh> entry;
    bool inserted = false;  // false: the id was present and the stored entry is returned
    std::vector<MeshId> evicted_ids;
  };

  // Stores `mesh` under `id`, evicting least recently used meshes that no request holds until
  // the budget is met. When the id is present already, returns the stored entry and changes
  // nothing but its recency. ResourceExhausted when the mesh alone exceeds the budget, or when
  // the meshes in use leave no room for it (nothing is evicted in that case).
  absl::StatusOr<InsertResult> Insert(MeshId id, std::string name,
                                      std::shared_ptr<const PreparedMesh> mesh);

  // The entry, marked most recently used; nullptr when absent.
  std::shared_ptr<const CachedMesh> Find(const MeshId& id);
  // Whether the id is stored, without touching its recency.
  bool Contains(const MeshId& id) const;
  // Removes the entry; requests holding it finish normally. Returns the bytes it accounted for,
  // or nullopt when absent.
  std::optional<std::size_t> Erase(const MeshId& id);
  // All entries, most recently used first.
  std::vector<std::shared_ptr<const CachedMesh>> List() const;

  std::size_t bytes_used() const;
  std::size_t budget_bytes() const { return budget_bytes_; }
  std::size_t size() const;
  MeshCacheCounters counters() const;

 private:
  using LruList = std::list<std::shared_ptr<const CachedMesh>>;  // front = most recent

  const std::size_t budget_bytes_;
  mutable std::mutex mutex_;
  LruList lru_;
  std::unordered_map<MeshId, LruList::iterator> index_;
  std::size_t bytes_used_ = 0;
  MeshCacheCounters counters_;
};

}  // namespace geodesic::service
