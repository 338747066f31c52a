#include "core/file_bytes.h"

#include <cerrno>
#include <filesystem>
#include <fstream>
#include <system_error>

#include "absl/strings/str_format.h"

namespace geodesic {

namespace {

std::string ErrnoMessage(int error) {
  return std::error_code(error, std::generic_category()).message();
}

}  // namespace

absl::StatusOr<std::string> ReadFileBytes(const std::string& path) {
  std::error_code fs_error;
  if (std::filesystem::is_directory(path, fs_error)) {
    return absl::InvalidArgumentError(absl::StrFormat("cannot open '%s': it is a directory", path));
  }
  errno = 0;
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    const int error = errno;
    const std::string reason = error != 0 ? ErrnoMessage(error) : "cannot be opened";
    if (error == EACCES || error == EPERM) {
      return absl::PermissionDeniedError(absl::StrFormat("cannot open '%s': %s", path, reason));
    }
    return absl::NotFoundError(absl::StrFormat("cannot open '%s': %s", path, reason));
  }
  std::string bytes;
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  in.seekg(0, std::ios::beg);
  if (size > 0) {
    bytes.resize(static_cast<std::size_t>(size));
    in.read(bytes.data(), size);
  }
  if (size < 0 || (size > 0 && !in)) {
    return absl::DataLossError(absl::StrFormat("cannot read '%s': %s", path,
                                               errno != 0 ? ErrnoMessage(errno) : "read failed"));
  }
  return bytes;
}

absl::Status WriteFileBytes(const std::string& path, std::string_view bytes) {
  errno = 0;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) {
    const int error = errno;
    const std::string message = absl::StrFormat(
        "cannot write '%s': %s", path, error != 0 ? ErrnoMessage(error) : "cannot be opened");
    if (error == ENOENT || error == ENOTDIR) return absl::NotFoundError(message);
    if (error == EACCES || error == EPERM || error == EROFS) {
      return absl::PermissionDeniedError(message);
    }
    return absl::DataLossError(message);
  }
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) {
    return absl::DataLossError(absl::StrFormat("cannot write '%s': %s", path,
                                               errno != 0 ? ErrnoMessage(errno) : "write failed"));
  }
  return absl::OkStatus();
}

}  // namespace geodesic
