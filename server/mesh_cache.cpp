#include "server/mesh_cache.h"

#include <utility>

#include "absl/strings/str_cat.h"

namespace geodesic::service {

absl::StatusOr<MeshCache::InsertResult> MeshCache::Insert(
    MeshId id, std::string name, std::shared_ptr<const PreparedMesh> mesh) {
  auto entry = std::make_shared<CachedMesh>();
  // The name is held as long as the mesh (in the entry and its info): it counts in the budget.
  entry->bytes = mesh->memory_bytes() + 2 * name.size();
  entry->info = MeshInfo::Describe(id, name, *mesh);
  entry->info.memory_bytes = entry->bytes;
  entry->id = std::move(id);
  entry->name = std::move(name);
  entry->mesh = std::move(mesh);

  std::lock_guard<std::mutex> lock(mutex_);
  InsertResult result;
  if (auto it = index_.find(entry->id); it != index_.end()) {
    lru_.splice(lru_.begin(), lru_, it->second);
    result.entry = *it->second;
    return result;
  }
  if (entry->bytes > budget_bytes_) {
    return absl::ResourceExhaustedError(absl::StrCat("mesh needs ", entry->bytes,
                                                     " bytes, more than the whole cache budget of ",
                                                     budget_bytes_, " bytes (--cache-bytes)"));
  }
  // Plan the evictions first so that nothing is evicted when the mesh cannot fit anyway.
  // Under the lock a use_count of 1 means only the cache holds the entry, and no request can
  // acquire it without the lock, so the check cannot race with a new user.
  std::size_t reclaimable = 0;
  std::vector<LruList::iterator> victims;
  for (auto it = lru_.end();
       it != lru_.begin() && bytes_used_ - reclaimable + entry->bytes > budget_bytes_;) {
    --it;
    if (it->use_count() == 1) {
      reclaimable += (*it)->bytes;
      victims.push_back(it);
    }
  }
  if (bytes_used_ - reclaimable + entry->bytes > budget_bytes_) {
    return absl::ResourceExhaustedError(
        absl::StrCat("mesh needs ", entry->bytes, " bytes but only ",
                     budget_bytes_ - (bytes_used_ - reclaimable), " of the cache budget of ",
                     budget_bytes_, " bytes can be freed; the rest is held by running requests"));
  }
  counters_.evictions += victims.size();
  for (LruList::iterator victim : victims) {
    result.evicted_ids.push_back((*victim)->id);
    bytes_used_ -= (*victim)->bytes;
    index_.erase((*victim)->id);
    lru_.erase(victim);
  }
  bytes_used_ += entry->bytes;
  lru_.push_front(entry);
  index_.emplace(entry->id, lru_.begin());
  result.entry = std::move(entry);
  result.inserted = true;
  return result;
}

std::shared_ptr<const CachedMesh> MeshCache::Find(const MeshId& id) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = index_.find(id);
  if (it == index_.end()) {
    ++counters_.misses;
    return nullptr;
  }
  ++counters_.hits;
  lru_.splice(lru_.begin(), lru_, it->second);
  return *it->second;
}

MeshCacheCounters MeshCache::counters() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return counters_;
}

bool MeshCache::Contains(const MeshId& id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return index_.contains(id);
}

std::optional<std::size_t> MeshCache::Erase(const MeshId& id) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = index_.find(id);
  if (it == index_.end()) return std::nullopt;
  const std::size_t bytes = (*it->second)->bytes;
  bytes_used_ -= bytes;
  lru_.erase(it->second);
  index_.erase(it);
  return bytes;
}

std::vector<std::shared_ptr<const CachedMesh>> MeshCache::List() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return {lru_.begin(), lru_.end()};
}

std::size_t MeshCache::bytes_used() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return bytes_used_;
}

std::size_t MeshCache::size() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return lru_.size();
}

}  // namespace geodesic::service
