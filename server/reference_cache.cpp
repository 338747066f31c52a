#include "server/reference_cache.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cstring>
#include <tuple>
#include <variant>
#include <vector>

namespace geodesic::service {
namespace {

// A source as a totally ordered tuple: vertices first, then face points by face and the bit
// patterns of their coordinates. Bit patterns, not values, so that the key is exact: two
// sources share a key only when the solver sees identical inputs.
using SourceTuple = std::tuple<int, std::uint32_t, std::array<std::uint64_t, 3>>;

SourceTuple ToTuple(const SurfacePoint& point) {
  if (const VertexId* vertex = std::get_if<VertexId>(&point.location)) {
    return {0, *vertex, {0, 0, 0}};
  }
  const FacePoint& face = std::get<FacePoint>(point.location);
  return {1,
          face.face,
          {std::bit_cast<std::uint64_t>(face.barycentric[0]),
           std::bit_cast<std::uint64_t>(face.barycentric[1]),
           std::bit_cast<std::uint64_t>(face.barycentric[2])}};
}

template <typename T>
void AppendBytes(std::string& out, const T& value) {
  char buffer[sizeof(T)];
  std::memcpy(buffer, &value, sizeof(T));
  out.append(buffer, sizeof(T));
}

}  // namespace

ReferenceKey MakeReferenceKey(const std::string& mesh_id, std::span<const SurfacePoint> sources,
                              double max_distance) {
  std::vector<SourceTuple> tuples;
  tuples.reserve(sources.size());
  for (const SurfacePoint& source : sources) tuples.push_back(ToTuple(source));
  std::sort(tuples.begin(), tuples.end());
  tuples.erase(std::unique(tuples.begin(), tuples.end()), tuples.end());

  ReferenceKey key;
  key.mesh_id = mesh_id;
  key.bytes.reserve(mesh_id.size() + 1 + 8 + tuples.size() * 29);
  key.bytes.append(mesh_id);
  key.bytes.push_back('\0');
  AppendBytes(key.bytes, std::bit_cast<std::uint64_t>(max_distance));
  for (const SourceTuple& t : tuples) {
    key.bytes.push_back(static_cast<char>(std::get<0>(t)));
    AppendBytes(key.bytes, std::get<1>(t));
    if (std::get<0>(t) == 1) {
      for (std::uint64_t b : std::get<2>(t)) AppendBytes(key.bytes, b);
    }
  }
  return key;
}

std::shared_ptr<const DistanceField> ReferenceFieldCache::Find(const ReferenceKey& key) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = index_.find(key.bytes);
  if (it == index_.end()) {
    ++misses_;
    return nullptr;
  }
  ++hits_;
  lru_.splice(lru_.begin(), lru_, it->second);
  return it->second->field;
}

void ReferenceFieldCache::Insert(const ReferenceKey& key,
                                 std::shared_ptr<const DistanceField> field) {
  const std::size_t bytes = field->memory_bytes();
  if (bytes > budget_bytes_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  if (auto it = index_.find(key.bytes); it != index_.end()) {
    bytes_used_ -= it->second->bytes;
    lru_.erase(it->second);
    index_.erase(it);
  }
  lru_.push_front(Entry{key, std::move(field), bytes});
  index_.emplace(key.bytes, lru_.begin());
  bytes_used_ += bytes;
  EvictOverBudgetLocked();
}

void ReferenceFieldCache::EraseMesh(const std::string& mesh_id) {
  std::lock_guard<std::mutex> lock(mutex_);
  for (auto it = lru_.begin(); it != lru_.end();) {
    if (it->key.mesh_id == mesh_id) {
      bytes_used_ -= it->bytes;
      index_.erase(it->key.bytes);
      it = lru_.erase(it);
    } else {
      ++it;
    }
  }
}

void ReferenceFieldCache::EvictOverBudgetLocked() {
  while (bytes_used_ > budget_bytes_ && !lru_.empty()) {
    Entry& victim = lru_.back();
    bytes_used_ -= victim.bytes;
    index_.erase(victim.key.bytes);
    lru_.pop_back();
  }
}

ReferenceCacheStats ReferenceFieldCache::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return {hits_, misses_, lru_.size(), bytes_used_, budget_bytes_};
}

}  // namespace geodesic::service
