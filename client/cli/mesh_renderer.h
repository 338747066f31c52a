// A small software rasterizer that draws scalar fields on triangle meshes as pictures.
//
// Orthographic camera, z-buffer, supersampled anti-aliasing. The geometry is rasterized once per
// renderer (visibility does not depend on the field), then every panel shades the same visible
// samples with its own field: a colour map over a shared value range, isolines at evenly spaced
// values, Lambert plus ambient lighting. Back faces (the inside of the surface, seen through a
// hole) are drawn in neutral grey without field, so holes stand out against the coloured
// outside. Independent of the geodesic core: it takes plain arrays.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace geodesic::cli {

using Point3 = std::array<double, 3>;
using Rgb = std::array<double, 3>;  // components in [0, 1]

// 8-bit RGB pixels, row by row from the top, 3 bytes per pixel.
struct RgbImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> pixels;  // width * height * 3

  RgbImage() = default;
  RgbImage(int w, int h, Rgb fill);
  std::array<std::uint8_t, 3> at(int x, int y) const;
};

struct RenderCamera {
  // Direction from the mesh towards the eye; need not be unit length, must not be zero.
  Point3 view_direction = {0, 0, 1};
  // Points up on the screen (its component along view_direction is ignored); when it is
  // parallel to view_direction another axis is used.
  Point3 up = {0, 1, 0};
  // Empty border around the mesh's projected bounding box, as a fraction of the panel size.
  double margin = 0.04;
  // Magnification over the framing that fits the whole mesh (1: all of it visible), about
  // `focus` when it is set (that point lands in the panel centre), else about the centre of the
  // projected bounding box. Close-ups of a hole: zoom 3 with the focus on its rim.
  double zoom = 1;
  std::optional<Point3> focus;
};

struct RenderOptions {
  int width = 600;   // pixels per panel
  int height = 600;  // pixels per panel
  // Samples per pixel along each axis (3 → 9 samples); the box filter average anti-aliases
  // silhouettes and isolines.
  int supersampling = 3;
  // Lighting: colour * (ambient + diffuse * max(0, n·l)), light slightly above and left of the
  // eye so that relief reads.
  double ambient = 0.38;
  double diffuse = 0.62;
  Rgb background = {1, 1, 1};
  Rgb back_face = {0.78, 0.78, 0.76};  // the inside of the surface
  Rgb unreached = {0.55, 0.55, 0.55};  // faces with a non-finite field value
  Rgb highlight = {1.0, 0.50, 0.05};   // tint of the highlighted (e.g. shadow) region
  double highlight_strength = 0.6;     // blend weight of the tint
};

struct PanelStyle {
  // [value_min, value_max] maps onto viridis from 0.15 (purple) to 1 (yellow); values outside
  // are clamped. Give every panel the same range so colours compare across panels.
  double value_min = 0;
  double value_max = 1;
  // Isolines at value_min + k * (value_max - value_min) / num_isolines, k = 1 .. num_isolines-1;
  // 0 draws none.
  int num_isolines = 20;
  double isoline_width = 1.3;  // pixels
  Rgb isoline_color = {0.08, 0.08, 0.10};
};

// A marker drawn on top of the surface where a vertex is visible (e.g. the source).
struct VertexMarker {
  std::uint32_t vertex = 0;
  double radius = 5;  // pixels
  Rgb color = {0.90, 0.05, 0.10};
};

// A polyline drawn on top of the surface where it is visible (e.g. a geodesic path).
struct Polyline {
  std::vector<Point3> points;
  double width = 3;  // pixels
  Rgb color = {0.95, 0.10, 0.45};
};

// The perceptually uniform 'viridis' colour map (matplotlib, CC0), t clamped to [0, 1].
Rgb Viridis(double t);

class MeshRenderer {
 public:
  // Validates the input (indices in range, finite coordinates, at least one face, sizes and
  // options in range; InvalidArgument naming the first offender), frames the camera on the
  // mesh's bounding box and rasterizes the geometry.
  static absl::StatusOr<MeshRenderer> Create(std::span<const Point3> positions,
                                             std::span<const std::array<std::uint32_t, 3>> faces,
                                             const RenderCamera& camera,
                                             const RenderOptions& options);

  // One panel of options.width x options.height: `field` has one value per vertex (+inf or NaN
  // marks unreached vertices); `highlight` is empty or has one 0/1 per vertex, and the region
  // where its interpolation exceeds 1/2 is tinted; `markers` and `polylines` (InvalidArgument
  // for a non-finite point) are drawn where visible.
  absl::StatusOr<RgbImage> RenderPanel(std::span<const double> field,
                                       std::span<const std::uint8_t> highlight,
                                       std::span<const VertexMarker> markers,
                                       const PanelStyle& style,
                                       std::span<const Polyline> polylines = {}) const;

  // How many samples show front faces, back faces and background (for tests and diagnostics).
  struct Coverage {
    std::size_t front = 0, back = 0, background = 0;
  };
  Coverage coverage() const;

 private:
  MeshRenderer() = default;

  // One supersample: the visible face (or -1) and the barycentric weights of its corners 1, 2.
  struct Sample {
    float depth;
    std::int32_t face;
    float w1, w2;
  };

  void Rasterize();
  std::array<double, 2> Project(const Point3& p) const;  // supersample pixel coordinates
  double Depth(const Point3& p) const;                   // larger is nearer the eye

  std::vector<Point3> positions_;
  std::vector<std::array<std::uint32_t, 3>> faces_;
  std::vector<Point3> vertex_normals_;
  std::vector<std::uint8_t> front_facing_;  // per face
  RenderOptions options_;
  Point3 eye_, right_, up_, light_;
  Point3 center_;
  double scale_ = 1;  // supersample pixels per model unit
  int samples_x_ = 0, samples_y_ = 0;
  std::vector<Sample> samples_;
};

// Places panels of the same height side by side, left to right; the first pixel column of every
// panel but the first becomes a grey dividing rule.
RgbImage ConcatenateHorizontally(std::span<const RgbImage> panels);

}  // namespace geodesic::cli
