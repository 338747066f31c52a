#include "client/cli/png_image.h"

#include <png.h>

#include <cstdio>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace geodesic::cli {

absl::Status WritePng(const std::string& path, const RgbImage& image) {
  if (image.width <= 0 || image.height <= 0 ||
      image.pixels.size() != static_cast<std::size_t>(image.width) * image.height * 3) {
    return absl::InvalidArgumentError(
        absl::StrFormat("cannot write %s: the image is %dx%d with %d bytes of pixels", path,
                        image.width, image.height, image.pixels.size()));
  }
  // Open the file ourselves so that a path we cannot write is reported as such, not as a
  // generic libpng failure.
  std::FILE* file = std::fopen(path.c_str(), "wb");
  if (file == nullptr) {
    return absl::PermissionDeniedError(absl::StrCat("cannot open ", path, " for writing"));
  }
  png_image png{};
  png.version = PNG_IMAGE_VERSION;
  png.width = static_cast<png_uint_32>(image.width);
  png.height = static_cast<png_uint_32>(image.height);
  png.format = PNG_FORMAT_RGB;
  const int ok = png_image_write_to_stdio(&png, file, /*convert_to_8_bit=*/0, image.pixels.data(),
                                          /*row_stride=*/0, /*colormap=*/nullptr);
  const std::string message = png.message;
  png_image_free(&png);
  const bool closed = std::fclose(file) == 0;
  if (!ok) return absl::InternalError(absl::StrCat("libpng failed writing ", path, ": ", message));
  if (!closed) return absl::DataLossError(absl::StrCat("failed writing ", path));
  return absl::OkStatus();
}

absl::StatusOr<RgbImage> ReadPng(const std::string& path) {
  png_image png{};
  png.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&png, path.c_str())) {
    const std::string message = png.message;
    png_image_free(&png);
    return absl::InvalidArgumentError(absl::StrCat("cannot read ", path, " as PNG: ", message));
  }
  png.format = PNG_FORMAT_RGB;
  RgbImage image;
  image.width = static_cast<int>(png.width);
  image.height = static_cast<int>(png.height);
  image.pixels.resize(PNG_IMAGE_SIZE(png));
  png_color white{255, 255, 255};
  if (!png_image_finish_read(&png, &white, image.pixels.data(), /*row_stride=*/0,
                             /*colormap=*/nullptr)) {
    const std::string message = png.message;
    png_image_free(&png);
    return absl::InvalidArgumentError(absl::StrCat("cannot decode ", path, ": ", message));
  }
  png_image_free(&png);
  return image;
}

}  // namespace geodesic::cli
