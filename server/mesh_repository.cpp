#include "server/mesh_repository.h"

#include <algorithm>
#include <chrono>
#include <iterator>
#include <set>
#include <utility>

#include "absl/strings/str_cat.h"
#include "core/status_macros.h"

namespace geodesic::service {
namespace {

using Clock = std::chrono::steady_clock;

double MillisecondsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

}  // namespace

MeshRepository::MeshRepository(std::size_t cache_bytes, std::size_t reference_cache_bytes,
                               MeshStore* store)
    : meshes_(cache_bytes), references_(reference_cache_bytes), store_(store) {}

// Puts a prepared mesh in the memory cache (dropping the reference fields of the meshes it
// evicts) and records it in the store's catalogue.
absl::StatusOr<MeshCache::InsertResult> MeshRepository::Insert(
    const MeshId& id, const std::string& name, std::shared_ptr<const PreparedMesh> mesh) {
  ASSIGN_OR_RETURN(MeshCache::InsertResult inserted, meshes_.Insert(id, name, std::move(mesh)));
  for (const MeshId& evicted : inserted.evicted_ids) references_.EraseMesh(evicted.str());
  if (store_ != nullptr) store_->RecordInfo(inserted.entry->info);
  return inserted;
}

// In a shared store another server may have deleted a mesh this one still caches: the file is
// the truth, so the cached copy goes too.
std::shared_ptr<const CachedMesh> MeshRepository::FindCached(const MeshId& id) {
  std::shared_ptr<const CachedMesh> cached = meshes_.Find(id);
  if (cached != nullptr && store_ != nullptr && store_->shared() && !store_->Contains(id.str())) {
    cached.reset();
    meshes_.Erase(id);
    references_.EraseMesh(id.str());
  }
  return cached;
}

absl::StatusOr<MeshRepository::Location> MeshRepository::Locate(std::string_view mesh_id) {
  ASSIGN_OR_RETURN(MeshId id, MeshId::Parse(mesh_id));
  Location location{id, FindCached(id)};
  // Shared: a mesh another server stored is found here too, and read back by Get.
  if (location.cached != nullptr || (store_ != nullptr && store_->Contains(id.str()))) {
    return location;
  }
  return absl::NotFoundError(
      absl::StrCat("no mesh with id ", id.str(),
                   store_ != nullptr ? " (never uploaded, or deleted)"
                                     : " (never uploaded, deleted, or evicted from the cache)"));
}

absl::StatusOr<std::shared_ptr<const CachedMesh>> MeshRepository::Get(Location location) {
  if (location.cached != nullptr) return std::move(location.cached);
  return ReloadFromStore(location.id);
}

std::shared_ptr<const CachedMesh> MeshRepository::FindStored(const MeshId& id) {
  std::shared_ptr<const CachedMesh> stored = FindCached(id);
  if (stored == nullptr && store_ != nullptr && store_->Contains(id.str())) {
    Reloaded reloaded = ReloadFromStore(id);
    if (reloaded.ok()) stored = *std::move(reloaded);  // otherwise: to be stored anew
  }
  return stored;
}

// Reads a mesh evicted from memory back from the store and prepares it as its upload did.
MeshRepository::Reloaded MeshRepository::ReadBackAndPrepare(const MeshId& id) {
  absl::StatusOr<StoredMesh> stored = store_->Read(id.str());
  if (!stored.ok() && stored.status().code() == absl::StatusCode::kNotFound) {
    return absl::NotFoundError(absl::StrCat("no mesh with id ", id.str(), " (deleted)"));
  }
  if (!stored.ok()) {
    return absl::DataLossError(
        absl::StrCat("mesh ", id.str(),
                     " is in the store but cannot be read back: ", stored.status().message()));
  }
  ASSIGN_OR_RETURN(MeshCache::InsertResult inserted,
                   Insert(id, stored->name, PreparedMesh::Create(std::move(stored->mesh))));
  store_reloads_.fetch_add(1, std::memory_order_relaxed);
  return inserted.entry;
}

// Reading and preparing a large mesh takes seconds, so calls that need the same mesh meanwhile
// wait for that one read instead of repeating it.
MeshRepository::Reloaded MeshRepository::ReloadFromStore(const MeshId& id) {
  std::promise<Reloaded> promise;
  std::shared_future<Reloaded> pending;
  {
    std::lock_guard<std::mutex> lock(reloads_mutex_);
    // Another call may have brought it back since this one found it missing.
    if (std::shared_ptr<const CachedMesh> mesh = meshes_.Find(id)) return mesh;
    const auto it = reloads_.find(id);
    if (it != reloads_.end()) {
      pending = it->second;
    } else {
      reloads_.emplace(id, promise.get_future().share());
    }
  }
  if (pending.valid()) return pending.get();
  Reloaded reloaded = ReadBackAndPrepare(id);
  {
    std::lock_guard<std::mutex> lock(reloads_mutex_);
    reloads_.erase(id);
  }
  promise.set_value(reloaded);
  return reloaded;
}

absl::StatusOr<MeshRepository::PutResult> MeshRepository::Put(
    const MeshId& id, const std::string& name, std::shared_ptr<const PreparedMesh> mesh) {
  PutResult result;
  // Durable before acknowledged: the file is on disk before the mesh can be used or the client
  // hears OK.
  bool newly_stored = false;
  if (store_ != nullptr) {
    const Clock::time_point start = Clock::now();
    absl::StatusOr<bool> written = store_->Write(id.str(), name, mesh->mesh());
    result.store_ms = MillisecondsSince(start);
    if (!written.ok()) {
      return absl::UnavailableError(
          absl::StrCat("the mesh could not be stored durably: ", written.status().message()));
    }
    newly_stored = *written;
  }
  absl::StatusOr<MeshCache::InsertResult> inserted = Insert(id, name, std::move(mesh));
  if (!inserted.ok()) {
    // Not acknowledged, so not kept; a file that was there before stays (it was acknowledged).
    // In a shared store another server may have acknowledged the same file meanwhile.
    if (newly_stored && !store_->shared()) (void)store_->Remove(id.str());
    return inserted.status();
  }
  result.entry = std::move(inserted->entry);
  result.inserted = inserted->inserted;
  return result;
}

absl::StatusOr<MeshInfo> MeshRepository::Info(std::string_view mesh_id) {
  ASSIGN_OR_RETURN(Location location, Locate(mesh_id));
  if (location.cached != nullptr) return location.cached->info;
  // An evicted mesh is answered from the store's record of it.
  std::optional<MeshInfo> stored = store_->Info(location.id.str());
  if (stored.has_value()) return *std::move(stored);
  if (store_->shared()) {
    // Stored by another server of the shared store: this one reads it back (InfoNeedsRead).
    ASSIGN_OR_RETURN(std::shared_ptr<const CachedMesh> read, Get(std::move(location)));
    return read->info;
  }
  return absl::NotFoundError(absl::StrCat("no mesh with id ", location.id.str(), " (deleted)"));
}

bool MeshRepository::InfoNeedsRead(std::string_view mesh_id) {
  if (store_ == nullptr || !store_->shared()) return false;
  absl::StatusOr<MeshId> id = MeshId::Parse(mesh_id);
  return id.ok() && meshes_.Find(*id) == nullptr && !store_->Info(id->str()).has_value() &&
         store_->Contains(id->str());
}

std::vector<MeshInfo> MeshRepository::List() const {
  std::vector<MeshInfo> infos;
  std::set<MeshId> listed;
  for (const std::shared_ptr<const CachedMesh>& entry : meshes_.List()) {
    // Shared: not a mesh another server deleted since this one cached it.
    if (store_ != nullptr && store_->shared() && !store_->Contains(entry->id.str())) continue;
    infos.push_back(entry->info);
    listed.insert(entry->id);
  }
  // Meshes evicted from memory but kept in the store are still available.
  if (store_ != nullptr) {
    for (MeshInfo& info : store_->Infos()) {
      if (!listed.contains(info.id)) infos.push_back(std::move(info));
    }
  }
  return infos;
}

MeshRepository::Page MeshRepository::ListPage(std::size_t page_size,
                                              const std::optional<MeshId>& after) const {
  std::vector<MeshInfo> infos = List();
  std::sort(infos.begin(), infos.end(),
            [](const MeshInfo& a, const MeshInfo& b) { return a.id < b.id; });
  Page page;
  auto first = infos.begin();
  if (after.has_value()) {
    first = std::upper_bound(infos.begin(), infos.end(), *after,
                             [](const MeshId& id, const MeshInfo& info) { return id < info.id; });
  }
  const std::size_t available = static_cast<std::size_t>(infos.end() - first);
  const std::size_t count = std::min(page_size, available);
  page.meshes.assign(std::make_move_iterator(first), std::make_move_iterator(first + count));
  page.more = available > count;
  return page;
}

absl::StatusOr<std::size_t> MeshRepository::Erase(std::string_view mesh_id) {
  ASSIGN_OR_RETURN(MeshId id, MeshId::Parse(mesh_id));
  // The mesh first, then its fields: see Compute for the interleaving with a running query.
  const std::optional<std::size_t> freed = meshes_.Erase(id);
  references_.EraseMesh(id.str());
  bool removed_file = false;
  if (store_ != nullptr) {
    absl::StatusOr<bool> removed = store_->Remove(id.str());
    if (!removed.ok()) {
      return absl::InternalError(
          absl::StrCat("the mesh's file could not be removed: ", removed.status().message()));
    }
    removed_file = *removed;
  }
  if (!freed.has_value() && !removed_file) {
    return absl::NotFoundError(absl::StrCat("no mesh with id ", id.str()));
  }
  return freed.value_or(0);
}

absl::StatusOr<DistanceOutcome> MeshRepository::Compute(const CachedMesh& mesh,
                                                        std::span<const SurfacePoint> sources,
                                                        const DistanceOptions& options,
                                                        const ExecutionContext& execution,
                                                        std::span<const SurfacePoint> targets) {
  RETURN_IF_ERROR(options.Validate());
  const Clock::time_point start = Clock::now();
  const PreparedMesh& prepared = *mesh.mesh;
  RETURN_IF_ERROR(CheckSourcesCanPropagate(prepared.mesh(), sources));
  RETURN_IF_ERROR(ValidateTargets(prepared.mesh(), targets));

  DistanceOutcome outcome;
  outcome.num_vertices = prepared.mesh().num_vertices();
  const ReferenceKey key = MakeReferenceKey(mesh.id.str(), sources, options.max_distance);
  std::shared_ptr<const DistanceField> reference = references_.Find(key);
  outcome.reference_cache_hit = reference != nullptr;
  if (!outcome.reference_cache_hit) {
    // The reference and the answer at once (side by side where they can be,
    // AnswerWithNewReference).
    const std::vector<VertexId> stop = TargetStopVertices(prepared, options.method, targets);
    ASSIGN_OR_RETURN(outcome.answer, AnswerWithNewReference(prepared, sources, options, execution,
                                                            stop, &reference));
    // A march stopped at the targets is final only as far as they needed.
    if (stop.empty()) {
      references_.Insert(key, reference);
      // Erase and eviction drop the mesh, then its fields. Checking after the insert covers
      // every interleaving: either the drop of the fields comes later and removes this one, or
      // the mesh is already gone here and this query removes it.
      if (!meshes_.Contains(mesh.id)) references_.EraseMesh(mesh.id.str());
    }
  } else {
    ASSIGN_OR_RETURN(outcome.answer, AnswerFromReference(prepared, sources, options,
                                                         std::move(reference), execution));
  }
  if (!targets.empty())
    RETURN_IF_ERROR(RestrictToTargets(prepared.mesh(), targets, outcome.answer));
  outcome.compute_ms = MillisecondsSince(start);
  return outcome;
}

StoreLoadReport MeshRepository::LoadStore(
    const std::function<void(const std::string& file, const std::string& reason)>& on_skip) {
  StoreLoadReport report;
  if (store_ == nullptr) return report;
  const Clock::time_point start = Clock::now();
  report.temp_files_removed = store_->temp_files_removed();
  store_->LoadAll(
      [&](StoredMesh stored) {
        // The store checked the file name against the content, so the name is a valid id.
        absl::StatusOr<MeshId> id = MeshId::Parse(stored.id);
        absl::Status status = id.status();
        if (id.ok()) {
          status = Insert(*id, stored.name, PreparedMesh::Create(std::move(stored.mesh))).status();
        }
        if (!status.ok()) {
          ++report.skipped;
          on_skip(absl::StrCat(stored.id, MeshStore::kSuffix), std::string(status.message()));
          return;
        }
        ++report.loaded;
      },
      [&](const SkippedStoreFile& skipped) {
        ++report.skipped;
        on_skip(skipped.file, skipped.reason);
      });
  report.ms = MillisecondsSince(start);
  return report;
}

}  // namespace geodesic::service
