// A 5x7 pixel font for panel labels: ASCII letters, digits, space and - . , : ( ) / % = + _ ?
#pragma once

#include "absl/status/status.h"
#include "absl/strings/string_view.h"
#include "client/cli/mesh_renderer.h"

namespace geodesic::cli {

// Each glyph cell is 6 x 9 font pixels (one column and two rows of spacing), times `scale`.
inline constexpr int kGlyphCellWidth = 6;
inline constexpr int kGlyphCellHeight = 9;

// InvalidArgument naming the first character the font cannot draw.
absl::Status CheckDrawable(absl::string_view text);

// Width in pixels of `text` drawn at `scale`.
int TextWidth(absl::string_view text, int scale);

// Draws `text` with its top-left corner at (x, y), clipped to the image; characters the font
// lacks are skipped (CheckDrawable reports them up front).
void DrawText(RgbImage& image, int x, int y, absl::string_view text, int scale, Rgb color);

}  // namespace geodesic::cli
