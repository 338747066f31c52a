// Whole-file reads and writes with precise errors, shared by the mesh and field formats.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace geodesic {

// The file's bytes. InvalidArgument for a directory, NotFound when it cannot be opened,
// PermissionDenied when access is refused, DataLoss when reading fails midway.
absl::StatusOr<std::string> ReadFileBytes(const std::string& path);

// The bytes of a regular file of at most `max_bytes`, for files a server reads at start-up (its
// store, token and TLS files). It never blocks (the file is opened with O_NONBLOCK, and a FIFO,
// socket or device is refused before any read) and never allocates more than the file's size,
// which is checked before reading. InvalidArgument "... is not a regular file" or "... has N
// bytes, more than M"; NotFound, PermissionDenied and DataLoss as ReadFileBytes.
absl::StatusOr<std::string> ReadRegularFileBytes(const std::string& path, std::uint64_t max_bytes);

// Replaces the file's content. NotFound when the directory does not exist, PermissionDenied when
// access is refused, DataLoss when writing fails.
absl::Status WriteFileBytes(const std::string& path, std::string_view bytes);

}  // namespace geodesic
