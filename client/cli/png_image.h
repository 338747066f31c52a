// PNG files through libpng's simplified API (libpng 1.6).
#pragma once

#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "client/cli/mesh_renderer.h"

namespace geodesic::cli {

// Writes 8-bit RGB. Errors: InvalidArgument for an empty or inconsistent image, and libpng's
// message (PermissionDenied when the file cannot be written) otherwise.
absl::Status WritePng(const std::string& path, const RgbImage& image);

// Reads any PNG libpng understands, converted to 8-bit RGB (alpha composited over white).
absl::StatusOr<RgbImage> ReadPng(const std::string& path);

}  // namespace geodesic::cli
