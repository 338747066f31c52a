// Whole-file reads and writes with precise errors, shared by the mesh and field formats.
#pragma once

#include <string>
#include <string_view>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace geodesic {

// The file's bytes. InvalidArgument for a directory, NotFound when it cannot be opened,
// PermissionDenied when access is refused, DataLoss when reading fails midway.
absl::StatusOr<std::string> ReadFileBytes(const std::string& path);

// Replaces the file's content. NotFound when the directory does not exist, PermissionDenied when
// access is refused, DataLoss when writing fails.
absl::Status WriteFileBytes(const std::string& path, std::string_view bytes);

}  // namespace geodesic
