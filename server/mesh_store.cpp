#include "server/mesh_store.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <system_error>
#include <utility>

#include "absl/strings/str_cat.h"
#include "common/mesh_id.h"
#include "core/file_bytes.h"
#include "core/status_macros.h"
#include "xxhash.h"

namespace geodesic::service {
namespace {

static_assert(std::endian::native == std::endian::little,
              "the store format is defined as little-endian");

constexpr char kMagic[8] = {'G', 'E', 'O', 'M', 'E', 'S', 'H', '\0'};
constexpr std::uint32_t kVersion = 1;
constexpr std::size_t kHeaderBytes = 32;
constexpr std::size_t kChecksumBytes = 8;
// A name longer than any upload may ever have carried is damage, not a name.
constexpr std::uint32_t kMaxNameBytes = kMaxStoredNameBytes;

template <typename T>
void Append(std::string* out, const T& value) {
  out->append(reinterpret_cast<const char*>(&value), sizeof(value));
}

template <typename T>
T ReadAt(std::string_view bytes, std::size_t offset) {
  T value;
  std::memcpy(&value, bytes.data() + offset, sizeof(value));
  return value;
}

absl::Status ErrnoStatus(const char* what, const std::string& path) {
  const int error = errno;
  return absl::InternalError(absl::StrCat(what, " ", path, ": ", std::strerror(error)));
}

// Writes all of `bytes` to `fd`, retrying short writes.
bool WriteAll(int fd, std::string_view bytes) {
  while (!bytes.empty()) {
    const ssize_t n = ::write(fd, bytes.data(), bytes.size());
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    bytes.remove_prefix(static_cast<std::size_t>(n));
  }
  return true;
}

// fsync of the directory makes a rename or unlink in it durable.
absl::Status SyncDirectory(const std::string& directory) {
  const int fd = ::open(directory.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return ErrnoStatus("cannot open directory", directory);
  const int result = ::fsync(fd);
  ::close(fd);
  if (result != 0) return ErrnoStatus("cannot fsync directory", directory);
  return absl::OkStatus();
}

bool IsStoredMeshFileName(std::string_view name, std::string* id) {
  const std::string_view suffix = MeshStore::kSuffix;
  if (name.size() <= suffix.size() || name.substr(name.size() - suffix.size()) != suffix) {
    return false;
  }
  *id = std::string(name.substr(0, name.size() - suffix.size()));
  return MeshId::IsWellFormed(*id);
}

// The single point that makes a store directory belong to one server, or to the servers that
// share it: a flock on its lock file, exclusive or shared, held until the store is destroyed (the
// kernel drops it when the process ends, so a crash leaves no stale lock).
absl::StatusOr<int> LockDirectory(const std::string& directory, StoreSharing sharing) {
  const std::string path = absl::StrCat(directory, "/", MeshStore::kLockFileName);
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0644);
  if (fd < 0) {
    const int error = errno;
    return absl::FailedPreconditionError(absl::StrCat("store directory ", directory,
                                                      ": cannot open its lock file ", path, ": ",
                                                      std::strerror(error)));
  }
  const bool shared = sharing == StoreSharing::kShared;
  if (::flock(fd, (shared ? LOCK_SH : LOCK_EX) | LOCK_NB) != 0) {
    const int error = errno;
    ::close(fd);
    if (error == EWOULDBLOCK) {
      return absl::FailedPreconditionError(absl::StrCat(
          "store directory ", directory, " is in use by another server (", path, " is locked",
          shared ? " by a server without --store-shared)"
                 : "); give each server its own --store directory, or start every server on "
                   "it with --store-shared"));
    }
    return absl::FailedPreconditionError(absl::StrCat(
        "store directory ", directory, ": cannot lock ", path, ": ", std::strerror(error)));
  }
  return fd;
}

}  // namespace

std::string EncodeStoredMesh(const std::string& name, const TriangleMesh& mesh) {
  std::string out;
  out.reserve(kHeaderBytes + name.size() + mesh.positions().size_bytes() +
              mesh.triangles().size_bytes() + kChecksumBytes);
  out.append(kMagic, sizeof(kMagic));
  Append(&out, kVersion);
  Append(&out, static_cast<std::uint32_t>(name.size()));
  Append(&out, static_cast<std::uint64_t>(mesh.num_vertices()));
  Append(&out, static_cast<std::uint64_t>(mesh.num_faces()));
  out.append(name);
  out.append(reinterpret_cast<const char*>(mesh.positions().data()), mesh.positions().size_bytes());
  out.append(reinterpret_cast<const char*>(mesh.triangles().data()), mesh.triangles().size_bytes());
  Append(&out, static_cast<std::uint64_t>(XXH3_64bits(out.data(), out.size())));
  return out;
}

absl::StatusOr<StoredMesh> DecodeStoredMesh(std::string_view bytes,
                                            const std::string& expected_id) {
  if (bytes.size() < kHeaderBytes + kChecksumBytes) {
    return absl::DataLossError(absl::StrCat(
        "file has ", bytes.size(), " bytes, fewer than a header and checksum (truncated)"));
  }
  if (std::memcmp(bytes.data(), kMagic, sizeof(kMagic)) != 0) {
    return absl::DataLossError("not a geodesic mesh store file (wrong magic)");
  }
  const auto version = ReadAt<std::uint32_t>(bytes, 8);
  if (version != kVersion) {
    return absl::DataLossError(
        absl::StrCat("format version ", version, " is not the supported version ", kVersion));
  }
  const auto name_bytes = ReadAt<std::uint32_t>(bytes, 12);
  const auto num_vertices = ReadAt<std::uint64_t>(bytes, 16);
  const auto num_faces = ReadAt<std::uint64_t>(bytes, 24);
  // Compare counts with the file size before multiplying, so a damaged count cannot overflow.
  const std::uint64_t payload = bytes.size() - kHeaderBytes - kChecksumBytes;
  if (name_bytes > kMaxNameBytes || num_vertices > payload / sizeof(Vec3) ||
      num_faces > payload / sizeof(Triangle) ||
      name_bytes + num_vertices * sizeof(Vec3) + num_faces * sizeof(Triangle) != payload) {
    return absl::DataLossError(absl::StrCat(
        "header (", num_vertices, " vertices, ", num_faces, " faces, name of ", name_bytes,
        " bytes) does not match the file size of ", bytes.size(), " bytes (truncated or damaged)"));
  }
  const std::size_t checked = bytes.size() - kChecksumBytes;
  const auto stored_checksum = ReadAt<std::uint64_t>(bytes, checked);
  if (XXH3_64bits(bytes.data(), checked) != stored_checksum) {
    return absl::DataLossError("checksum mismatch (the file is damaged)");
  }
  std::size_t offset = kHeaderBytes;
  std::string name(bytes.substr(offset, name_bytes));
  offset += name_bytes;
  std::vector<Vec3> positions(num_vertices);
  std::memcpy(positions.data(), bytes.data() + offset, num_vertices * sizeof(Vec3));
  offset += num_vertices * sizeof(Vec3);
  std::vector<Triangle> triangles(num_faces);
  std::memcpy(triangles.data(), bytes.data() + offset, num_faces * sizeof(Triangle));
  std::string id = MeshId::OfArrays(positions, triangles).str();
  if (id != expected_id) {
    return absl::DataLossError(
        absl::StrCat("content id ", id, " does not match the file name's id ", expected_id));
  }
  absl::StatusOr<TriangleMesh> mesh =
      TriangleMesh::Create(std::move(positions), std::move(triangles));
  if (!mesh.ok()) {
    return absl::DataLossError(
        absl::StrCat("stored arrays are not a valid mesh: ", mesh.status().message()));
  }
  return StoredMesh{std::move(id), std::move(name), *std::move(mesh)};
}

std::uint64_t MeshStore::MaxFileBytes(std::uint64_t max_vertices, std::uint64_t max_faces) {
  return kHeaderBytes + kMaxNameBytes + max_vertices * sizeof(Vec3) + max_faces * sizeof(Triangle) +
         kChecksumBytes;
}

MeshStore::~MeshStore() {
  if (lock_fd_ >= 0) ::close(lock_fd_);
}

absl::StatusOr<std::unique_ptr<MeshStore>> MeshStore::Open(const std::string& directory,
                                                           std::uint64_t max_file_bytes,
                                                           StoreSharing sharing) {
  if (directory.empty()) return absl::InvalidArgumentError("store directory is empty");
  std::error_code error;
  std::filesystem::create_directories(directory, error);
  if (error || !std::filesystem::is_directory(directory)) {
    return absl::FailedPreconditionError(
        absl::StrCat("store ", directory, " is not a directory that can be created or used",
                     error ? absl::StrCat(": ", error.message()) : ""));
  }
  if (::access(directory.c_str(), R_OK | W_OK | X_OK) != 0) {
    return absl::FailedPreconditionError(
        absl::StrCat("store directory ", directory, " is not readable and writable"));
  }
  std::unique_ptr<MeshStore> store(new MeshStore(directory, max_file_bytes, sharing));
  // Before anything in the directory is touched: an exclusive server's temporary files are
  // writes in flight, not leftovers.
  ASSIGN_OR_RETURN(store->lock_fd_, LockDirectory(directory, sharing));
  store->RemoveLeftoverTempFiles();
  if (store->temp_files_removed_ > 0) {
    if (absl::Status synced = SyncDirectory(directory); !synced.ok()) return synced;
  }
  return store;
}

// A temporary file is a write that never reached its rename: its upload was not acknowledged.
// In a shared directory it may also be another server's write in flight, which holds a lock on
// it (Write); only files no writer holds, and not just created, are leftovers there.
void MeshStore::RemoveLeftoverTempFiles() {
  std::error_code error;
  const auto now = std::filesystem::file_time_type::clock::now();
  for (const auto& entry : std::filesystem::directory_iterator(directory_, error)) {
    const std::string name = entry.path().filename().string();
    if (!name.starts_with(kTempPrefix) || !entry.is_regular_file()) continue;
    if (shared()) {
      const auto modified = std::filesystem::last_write_time(entry.path(), error);
      if (error || now - modified < std::chrono::seconds(kSharedTempGraceSeconds)) continue;
      const int fd = ::open(entry.path().c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW);
      if (fd < 0) continue;
      const bool unheld = ::flock(fd, LOCK_EX | LOCK_NB) == 0;
      ::close(fd);
      if (!unheld) continue;
    }
    std::filesystem::remove(entry.path(), error);
    if (!error) ++temp_files_removed_;
  }
}

std::string MeshStore::PathOf(const std::string& id) const {
  return absl::StrCat(directory_, "/", id, kSuffix);
}

absl::StatusOr<bool> MeshStore::Write(const std::string& id, const std::string& name,
                                      const TriangleMesh& mesh) {
  absl::StatusOr<bool> written = WriteFile(id, name, mesh);
  writes_.fetch_add(1, std::memory_order_relaxed);
  if (!written.ok()) write_errors_.fetch_add(1, std::memory_order_relaxed);
  return written;
}

absl::StatusOr<bool> MeshStore::WriteFile(const std::string& id, const std::string& name,
                                          const TriangleMesh& mesh) {
  if (name.size() > kMaxNameBytes) {
    // The reader would take the file for damage: never write what cannot be read back.
    return absl::InvalidArgumentError(absl::StrCat("mesh name has ", name.size(),
                                                   " bytes; the store holds names of at most ",
                                                   kMaxNameBytes, " bytes"));
  }
  static std::atomic<std::uint64_t> counter{0};
  const std::string final_path = PathOf(id);
  const std::string temp_path =
      absl::StrCat(directory_, "/", kTempPrefix, id, "-", ::getpid(), "-", counter.fetch_add(1));
  const std::string bytes = EncodeStoredMesh(name, mesh);

  const int fd = ::open(temp_path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) return ErrnoStatus("cannot create", temp_path);
  // Held until the file is renamed: a server opening a shared store leaves it alone meanwhile.
  (void)::flock(fd, LOCK_EX | LOCK_NB);
  const bool written = WriteAll(fd, bytes) && ::fsync(fd) == 0;
  absl::Status status = written ? absl::OkStatus() : ErrnoStatus("cannot write", temp_path);
  // The content names the file, so a rename over another server's file of the same id
  // replaces it with the same bytes: readers see the old file or the new one, never a mix.
  const bool existed = ::access(final_path.c_str(), F_OK) == 0;
  if (status.ok() && ::rename(temp_path.c_str(), final_path.c_str()) != 0) {
    status = ErrnoStatus("cannot rename into", final_path);
  }
  ::close(fd);
  if (!status.ok()) {
    ::unlink(temp_path.c_str());
    return status;
  }
  if (absl::Status synced = SyncDirectory(directory_); !synced.ok()) return synced;
  return !existed;
}

absl::StatusOr<bool> MeshStore::Remove(const std::string& id) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    infos_.erase(id);
  }
  const std::string path = PathOf(id);
  if (::unlink(path.c_str()) != 0) {
    if (errno == ENOENT) return false;
    return ErrnoStatus("cannot remove", path);
  }
  if (absl::Status synced = SyncDirectory(directory_); !synced.ok()) return synced;
  return true;
}

absl::StatusOr<StoredMesh> MeshStore::ReadFile(const std::string& file_name,
                                               const std::string& expected_id) const {
  reads_.fetch_add(1, std::memory_order_relaxed);
  absl::StatusOr<StoredMesh> stored = ReadAndDecode(file_name, expected_id);
  if (!stored.ok()) read_errors_.fetch_add(1, std::memory_order_relaxed);
  return stored;
}

MeshStoreCounters MeshStore::counters() const {
  return {.reads = reads_.load(),
          .read_errors = read_errors_.load(),
          .writes = writes_.load(),
          .write_errors = write_errors_.load()};
}

absl::StatusOr<StoredMesh> MeshStore::ReadAndDecode(const std::string& file_name,
                                                    const std::string& expected_id) const {
  // Checked before reading: the file must be a regular file (a FIFO would block the start) no
  // larger than a mesh within the limits (a huge file would be read into memory whole).
  absl::StatusOr<std::string> bytes =
      ReadRegularFileBytes(absl::StrCat(directory_, "/", file_name), max_file_bytes_);
  if (!bytes.ok()) {
    if (bytes.status().code() == absl::StatusCode::kInvalidArgument) {
      return absl::DataLossError(bytes.status().message());
    }
    return bytes.status();
  }
  return DecodeStoredMesh(*bytes, expected_id);
}

absl::StatusOr<StoredMesh> MeshStore::Read(const std::string& id) const {
  return ReadFile(absl::StrCat(id, kSuffix), id);
}

void MeshStore::LoadAll(const std::function<void(StoredMesh)>& on_mesh,
                        const std::function<void(const SkippedStoreFile&)>& on_skip) const {
  std::error_code error;
  std::vector<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator(directory_, error)) {
    names.push_back(entry.path().filename().string());
  }
  if (error) {
    on_skip({".", absl::StrCat("cannot list the directory: ", error.message())});
    return;
  }
  std::sort(names.begin(), names.end());  // a deterministic load (and log) order
  for (const std::string& name : names) {
    if (name == kLockFileName) continue;  // the store's own lock, not a foreign file
    std::string id;
    if (!IsStoredMeshFileName(name, &id)) {
      on_skip({name, absl::StrCat("not a stored mesh (expected <32 hex digit id>", kSuffix, ")")});
      continue;
    }
    absl::StatusOr<StoredMesh> stored = ReadFile(name, id);
    if (!stored.ok()) {
      on_skip({name, std::string(stored.status().message())});
      continue;
    }
    on_mesh(*std::move(stored));
  }
}

void MeshStore::RecordInfo(const MeshInfo& info) {
  std::lock_guard<std::mutex> lock(mutex_);
  infos_[info.id.str()] = info;
}

bool MeshStore::FileExists(const std::string& id) const {
  struct stat info;
  return ::stat(PathOf(id).c_str(), &info) == 0 && S_ISREG(info.st_mode);
}

bool MeshStore::Contains(const std::string& id) const {
  if (shared()) return FileExists(id);
  std::lock_guard<std::mutex> lock(mutex_);
  return infos_.contains(id);
}

std::optional<MeshInfo> MeshStore::Info(const std::string& id) const {
  std::optional<MeshInfo> info;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = infos_.find(id);
    if (it != infos_.end()) info = it->second;
  }
  if (info.has_value() && shared() && !FileExists(id)) return std::nullopt;
  return info;
}

std::vector<MeshInfo> MeshStore::Infos() const {
  std::vector<MeshInfo> infos;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    infos.reserve(infos_.size());
    for (const auto& [id, info] : infos_) infos.push_back(info);
  }
  if (shared()) {
    std::erase_if(infos, [&](const MeshInfo& info) { return !FileExists(info.id.str()); });
  }
  return infos;
}

}  // namespace geodesic::service
