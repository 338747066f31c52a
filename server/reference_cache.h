// Cache of plain-FMM reference fields, so that a lambda sweep or a switch between FMM and
// open-boundary on the same sources marches the reference once.
#pragma once

#include <cstddef>
#include <cstdint>
#include <list>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <unordered_map>

#include "core/fast_marching.h"
#include "core/surface_point.h"

namespace geodesic::service {

// The identity of a reference field: the mesh, the set of sources (order and repetition do not
// matter), and the distance limit. Built by MakeReferenceKey; opaque bytes otherwise.
struct ReferenceKey {
  std::string mesh_id;
  std::string bytes;  // mesh id, max_distance bits and the sorted, deduplicated sources
  friend bool operator==(const ReferenceKey&, const ReferenceKey&) = default;
};

ReferenceKey MakeReferenceKey(const std::string& mesh_id, std::span<const SurfacePoint> sources,
                              double max_distance);

struct ReferenceCacheStats {
  std::uint64_t hits = 0;
  std::uint64_t misses = 0;
  std::size_t entries = 0;
  std::size_t bytes_used = 0;
  std::size_t budget_bytes = 0;
};

// LRU under its own byte budget. Evicting an entry only drops the cache's reference: requests
// using the field keep it alive through their shared_ptr.
class ReferenceFieldCache {
 public:
  explicit ReferenceFieldCache(std::size_t budget_bytes) : budget_bytes_(budget_bytes) {}

  // The field, marked most recently used, or nullptr. Counts a hit or a miss.
  std::shared_ptr<const DistanceField> Find(const ReferenceKey& key);
  // Stores the field (replacing an equal key), evicting least recently used fields to stay
  // within the budget. A field larger than the whole budget is not stored.
  void Insert(const ReferenceKey& key, std::shared_ptr<const DistanceField> field);
  // Drops every field of the mesh (called when the mesh is deleted or evicted).
  void EraseMesh(const std::string& mesh_id);

  ReferenceCacheStats stats() const;

 private:
  struct Entry {
    ReferenceKey key;
    std::shared_ptr<const DistanceField> field;
    std::size_t bytes = 0;
  };
  using LruList = std::list<Entry>;  // front = most recent

  void EvictOverBudgetLocked();

  const std::size_t budget_bytes_;
  mutable std::mutex mutex_;
  LruList lru_;
  std::unordered_map<std::string, LruList::iterator> index_;  // by key.bytes
  std::size_t bytes_used_ = 0;
  std::uint64_t hits_ = 0;
  std::uint64_t misses_ = 0;
};

}  // namespace geodesic::service
