#include "core/file_bytes.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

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

absl::StatusOr<std::string> ReadRegularFileBytes(const std::string& path, std::uint64_t max_bytes) {
  // O_NONBLOCK: opening a FIFO for reading would otherwise wait for a writer. It does not change
  // how a regular file is read.
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    const int error = errno;
    const std::string message = absl::StrFormat("cannot open '%s': %s", path, ErrnoMessage(error));
    if (error == EACCES || error == EPERM) return absl::PermissionDeniedError(message);
    return absl::NotFoundError(message);
  }
  struct stat info;
  if (::fstat(fd, &info) != 0) {
    const int error = errno;
    ::close(fd);
    return absl::DataLossError(absl::StrFormat("cannot stat '%s': %s", path, ErrnoMessage(error)));
  }
  if (!S_ISREG(info.st_mode)) {
    ::close(fd);
    const char* kind = S_ISDIR(info.st_mode)    ? "a directory"
                       : S_ISFIFO(info.st_mode) ? "a FIFO"
                       : S_ISSOCK(info.st_mode) ? "a socket"
                                                : "a device";
    return absl::InvalidArgumentError(
        absl::StrFormat("'%s' is not a regular file (it is %s)", path, kind));
  }
  const auto size = static_cast<std::uint64_t>(info.st_size);
  if (size > max_bytes) {
    ::close(fd);
    return absl::InvalidArgumentError(
        absl::StrFormat("'%s' has %d bytes, more than the %d it may have", path, size, max_bytes));
  }
  std::string bytes(static_cast<std::size_t>(size), '\0');
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::read(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int error = n < 0 ? errno : 0;
      ::close(fd);
      return absl::DataLossError(absl::StrFormat(
          "cannot read '%s': %s", path,
          error != 0 ? ErrnoMessage(error) : "the file became shorter while it was read"));
    }
    done += static_cast<std::size_t>(n);
  }
  ::close(fd);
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
