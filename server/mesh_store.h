// The durable record of the uploaded meshes (geodesic-server --store DIR): one file per mesh,
// named after its content id, written with write-to-temp, fsync, rename, fsync-directory so that
// an acknowledged upload survives a crash or power loss, and a crash mid-write leaves either the
// old state or the new one, never a partial file under a final name.
//
// File format (version 1, all integers little-endian), "<mesh id>.mesh":
//   offset  size  field
//   0       8     magic "GEOMESH\0"
//   8       4     format version (1)
//   12      4     name length N in bytes
//   16      8     vertex count V
//   24      8     face count F
//   32      N     name (UTF-8, as uploaded)
//   32+N    24V   positions: x, y, z as IEEE-754 doubles per vertex
//   ...     12F   triangles: three uint32 vertex indices per face
//   end-8   8     XXH3-64 of every byte before it
// A reader checks the size implied by the header before reading, then the checksum, then that
// the arrays hash to the id in the file name and form a valid TriangleMesh.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "common/mesh_info.h"
#include "core/triangle_mesh.h"
#include "server/mesh_upload.h"

namespace geodesic::service {

// One mesh read back from the store, validated.
struct StoredMesh {
  std::string id;
  std::string name;
  TriangleMesh mesh;
};

// Whether one server has the directory to itself (the default) or several share it
// (--store-shared; docs/service.md, "A shared store").
//   kExclusive: Open takes the directory's lock file exclusively; a second server on it fails.
//   kShared: every server on the directory holds the lock shared (so no exclusive server can
//     open it, nor a shared one a directory an exclusive server holds). The files are the one
//     truth: Contains and Info ask the directory, not this process's memory, so a mesh another
//     server stored is found and one another server deleted is gone.
enum class StoreSharing { kExclusive, kShared };

// A file of the store directory that was not loaded, and why.
struct SkippedStoreFile {
  std::string file;  // the file name inside the directory
  std::string reason;
};

// File reads and writes since the store was opened (the metrics endpoint's counters). A read is
// one mesh file read back (after an eviction, or at start-up); a write is one durable Write.
struct MeshStoreCounters {
  std::uint64_t reads = 0;
  std::uint64_t read_errors = 0;  // of those, the ones that failed (missing, damaged, unreadable)
  std::uint64_t writes = 0;
  std::uint64_t write_errors = 0;
};

class MeshStore {
 public:
  // File name suffix of a stored mesh, and prefix of the temporary files writes go through.
  static constexpr char kSuffix[] = ".mesh";
  static constexpr char kTempPrefix[] = ".tmp-";

  // The lock file Open holds (flock) while the store is open; it is not a stored mesh.
  static constexpr char kLockFileName[] = ".lock";
  // A shared store leaves younger temporary files alone even when unlocked: a writer locks its
  // file just after creating it.
  static constexpr int kSharedTempGraceSeconds = 10;

  // The largest file a mesh within these counts (and a name of kMaxStoredNameBytes) can have.
  static std::uint64_t MaxFileBytes(std::uint64_t max_vertices, std::uint64_t max_faces);

  // Uses `directory`, creating it (and its parents) when absent, and takes it for this store
  // alone or shares it (see StoreSharing and kLockFileName). Removes the temporary files a
  // crash mid-write left behind: every one when exclusive; when shared, those no writer holds
  // (each write holds a lock on its temporary file) and older than kSharedTempGraceSeconds.
  // FailedPrecondition when it is not a writable directory, or "store directory ... is in use by
  // another server" when another store holds it in the other mode. A file larger than
  // `max_file_bytes` is not read: loading skips it, Read reports it as DataLoss.
  static absl::StatusOr<std::unique_ptr<MeshStore>> Open(
      const std::string& directory, std::uint64_t max_file_bytes,
      StoreSharing sharing = StoreSharing::kExclusive);
  static absl::StatusOr<std::unique_ptr<MeshStore>> Open(const std::string& directory) {
    return Open(directory,
                MaxFileBytes(UploadLimits{}.max_mesh_vertices, UploadLimits{}.max_mesh_faces));
  }
  // Releases the directory.
  ~MeshStore();
  MeshStore(const MeshStore&) = delete;
  MeshStore& operator=(const MeshStore&) = delete;

  // Writes the mesh durably under `id` (replacing a file of the same id) and returns when the
  // file and its directory entry are on disk. Returns true when no file of that id existed.
  absl::StatusOr<bool> Write(const std::string& id, const std::string& name,
                             const TriangleMesh& mesh);
  // Removes the mesh's file durably; false when there was none.
  absl::StatusOr<bool> Remove(const std::string& id);
  // Reads and validates one mesh. NotFound when absent, DataLoss for a damaged file.
  absl::StatusOr<StoredMesh> Read(const std::string& id) const;

  // Reads every file of the directory: each valid mesh goes to `on_mesh`, every other file
  // (damaged, truncated, foreign, misnamed) to `on_skip`. Never fails as a whole.
  void LoadAll(const std::function<void(StoredMesh)>& on_mesh,
               const std::function<void(const SkippedStoreFile&)>& on_skip) const;

  // The catalogue of what the store holds, for listing meshes that are not in memory: the
  // server records each mesh's info when it stores or loads it.
  void RecordInfo(const MeshInfo& info);
  // Whether the store holds the mesh: the catalogue's word when exclusive, the directory's when
  // shared (one stat).
  bool Contains(const std::string& id) const;
  // The recorded info of a stored mesh; nullopt when the store does not hold it, or (shared)
  // when this server has not recorded it (see Contains for which meshes are held).
  std::optional<MeshInfo> Info(const std::string& id) const;
  // The recorded infos (shared: of the meshes whose files are still there).
  std::vector<MeshInfo> Infos() const;
  bool shared() const { return sharing_ == StoreSharing::kShared; }

  const std::string& directory() const { return directory_; }
  // The temporary files Open removed.
  std::size_t temp_files_removed() const { return temp_files_removed_; }
  MeshStoreCounters counters() const;

 private:
  MeshStore(std::string directory, std::uint64_t max_file_bytes, StoreSharing sharing)
      : directory_(std::move(directory)), max_file_bytes_(max_file_bytes), sharing_(sharing) {}
  std::string PathOf(const std::string& id) const;
  bool FileExists(const std::string& id) const;
  void RemoveLeftoverTempFiles();
  absl::StatusOr<StoredMesh> ReadFile(const std::string& file_name,
                                      const std::string& expected_id) const;
  absl::StatusOr<StoredMesh> ReadAndDecode(const std::string& file_name,
                                           const std::string& expected_id) const;
  absl::StatusOr<bool> WriteFile(const std::string& id, const std::string& name,
                                 const TriangleMesh& mesh);

  const std::string directory_;
  const std::uint64_t max_file_bytes_;
  const StoreSharing sharing_;
  int lock_fd_ = -1;  // the open lock file, held with flock (LOCK_EX, or LOCK_SH when shared)
  std::size_t temp_files_removed_ = 0;
  mutable std::mutex mutex_;  // guards infos_
  std::map<std::string, MeshInfo> infos_;
  // Counted outside mutex_: reads and writes of different meshes run in parallel.
  mutable std::atomic<std::uint64_t> reads_{0}, read_errors_{0}, writes_{0}, write_errors_{0};
};

// The serialized form of a mesh (the file format above); exposed for tests that damage files.
std::string EncodeStoredMesh(const std::string& name, const TriangleMesh& mesh);
// Decodes and validates bytes of that form against `expected_id`; DataLoss naming the problem.
absl::StatusOr<StoredMesh> DecodeStoredMesh(std::string_view bytes, const std::string& expected_id);

}  // namespace geodesic::service
