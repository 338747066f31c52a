#include "client/cli/mesh_renderer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "absl/strings/str_format.h"

namespace geodesic::cli {
namespace {

Point3 Sub(const Point3& a, const Point3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Point3 Add(const Point3& a, const Point3& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
Point3 Scale(double s, const Point3& a) { return {s * a[0], s * a[1], s * a[2]}; }
double Dot(const Point3& a, const Point3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Point3 Cross(const Point3& a, const Point3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double Length(const Point3& a) { return std::sqrt(Dot(a, a)); }
Point3 Normalized(const Point3& a) {
  const double n = Length(a);
  return n > 0 ? Scale(1 / n, a) : Point3{0, 0, 0};
}
bool Finite(const Point3& p) {
  return std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]);
}

Rgb Mix(const Rgb& a, const Rgb& b, double t) {
  return {a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2] + t * (b[2] - a[2])};
}

std::uint8_t ToByte(double c) {
  return static_cast<std::uint8_t>(std::lround(255 * std::clamp(c, 0.0, 1.0)));
}

}  // namespace

RgbImage::RgbImage(int w, int h, Rgb fill) : width(w), height(h) {
  pixels.resize(static_cast<std::size_t>(w) * h * 3);
  for (std::size_t i = 0; i < pixels.size(); i += 3) {
    for (int c = 0; c < 3; ++c) pixels[i + c] = ToByte(fill[c]);
  }
}

std::array<std::uint8_t, 3> RgbImage::at(int x, int y) const {
  const std::size_t i = (static_cast<std::size_t>(y) * width + x) * 3;
  return {pixels[i], pixels[i + 1], pixels[i + 2]};
}

Rgb Viridis(double t) {
  // Nine evenly spaced samples of matplotlib's viridis; linear interpolation between them stays
  // within a few 8-bit steps of the full 256-entry table.
  static constexpr std::array<Rgb, 9> kKeys = {{
      {0x44 / 255.0, 0x01 / 255.0, 0x54 / 255.0},
      {0x47 / 255.0, 0x2c / 255.0, 0x7a / 255.0},
      {0x3b / 255.0, 0x51 / 255.0, 0x8b / 255.0},
      {0x2c / 255.0, 0x71 / 255.0, 0x8e / 255.0},
      {0x21 / 255.0, 0x90 / 255.0, 0x8d / 255.0},
      {0x27 / 255.0, 0xad / 255.0, 0x81 / 255.0},
      {0x5c / 255.0, 0xc8 / 255.0, 0x63 / 255.0},
      {0xaa / 255.0, 0xdc / 255.0, 0x32 / 255.0},
      {0xfd / 255.0, 0xe7 / 255.0, 0x25 / 255.0},
  }};
  if (!(t > 0)) return kKeys.front();  // also NaN
  if (t >= 1) return kKeys.back();
  const double x = t * (kKeys.size() - 1);
  const std::size_t i = static_cast<std::size_t>(x);
  return Mix(kKeys[i], kKeys[i + 1], x - i);
}

absl::StatusOr<MeshRenderer> MeshRenderer::Create(
    std::span<const Point3> positions, std::span<const std::array<std::uint32_t, 3>> faces,
    const RenderCamera& camera, const RenderOptions& options) {
  constexpr int kMaxPixels = 8192;
  if (options.width < 1 || options.width > kMaxPixels || options.height < 1 ||
      options.height > kMaxPixels) {
    return absl::InvalidArgumentError(absl::StrFormat("panel size %dx%d is outside 1..%d pixels",
                                                      options.width, options.height, kMaxPixels));
  }
  if (options.supersampling < 1 || options.supersampling > 8) {
    return absl::InvalidArgumentError(
        absl::StrFormat("supersampling %d is outside 1..8", options.supersampling));
  }
  if (!(camera.zoom > 0 && std::isfinite(camera.zoom))) {
    return absl::InvalidArgumentError(
        absl::StrFormat("zoom %g is not a positive finite number", camera.zoom));
  }
  if (camera.focus && !Finite(*camera.focus)) {
    return absl::InvalidArgumentError("the focus point must be finite");
  }
  if (!(camera.margin >= 0 && camera.margin < 0.5)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("camera margin %g is outside [0, 0.5)", camera.margin));
  }
  if (faces.empty()) return absl::InvalidArgumentError("the mesh has no faces to render");
  for (std::size_t v = 0; v < positions.size(); ++v) {
    if (!Finite(positions[v])) {
      return absl::InvalidArgumentError(
          absl::StrFormat("vertex %d has a non-finite coordinate", v));
    }
  }
  for (std::size_t f = 0; f < faces.size(); ++f) {
    for (std::uint32_t v : faces[f]) {
      if (v >= positions.size()) {
        return absl::InvalidArgumentError(absl::StrFormat(
            "face %d references vertex %d, but the mesh has %d vertices", f, v, positions.size()));
      }
    }
  }
  const Point3 eye = Normalized(camera.view_direction);
  if (!Finite(camera.view_direction) || Length(eye) == 0) {
    return absl::InvalidArgumentError("the view direction must be finite and non-zero");
  }
  if (!Finite(camera.up)) return absl::InvalidArgumentError("the up direction must be finite");

  MeshRenderer r;
  r.options_ = options;
  r.positions_.assign(positions.begin(), positions.end());
  r.faces_.assign(faces.begin(), faces.end());
  r.eye_ = eye;
  // Screen axes: `up` made orthogonal to the eye direction; when it is (nearly) parallel, fall
  // back to whichever coordinate axis is least aligned with the eye.
  Point3 up = Sub(camera.up, Scale(Dot(camera.up, eye), eye));
  if (Length(up) < 1e-6 * std::max(1.0, Length(camera.up))) {
    Point3 axis = {1, 0, 0};
    if (std::abs(eye[1]) < std::abs(eye[0]) && std::abs(eye[1]) <= std::abs(eye[2]))
      axis = {0, 1, 0};
    if (std::abs(eye[2]) < std::abs(eye[0]) && std::abs(eye[2]) < std::abs(eye[1]))
      axis = {0, 0, 1};
    up = Sub(axis, Scale(Dot(axis, eye), eye));
  }
  r.up_ = Normalized(up);
  r.right_ = Cross(r.up_, r.eye_);
  // A headlight slightly up and to the left, so that faces turned towards the eye are bright
  // and relief still shows.
  r.light_ = Normalized(Add(Add(r.eye_, Scale(0.35, r.up_)), Scale(-0.25, r.right_)));

  // Frame the projected bounding box of the vertices that faces use.
  double min_x = std::numeric_limits<double>::infinity(), max_x = -min_x;
  double min_y = min_x, max_y = -min_x;
  std::vector<std::uint8_t> used(positions.size(), 0);
  for (const auto& face : faces) {
    for (std::uint32_t v : face) used[v] = 1;
  }
  for (std::size_t v = 0; v < positions.size(); ++v) {
    if (!used[v]) continue;
    const double x = Dot(positions[v], r.right_), y = Dot(positions[v], r.up_);
    min_x = std::min(min_x, x);
    max_x = std::max(max_x, x);
    min_y = std::min(min_y, y);
    max_y = std::max(max_y, y);
  }
  const int ss = options.supersampling;
  r.samples_x_ = options.width * ss;
  r.samples_y_ = options.height * ss;
  const double usable_x = r.samples_x_ * (1 - 2 * camera.margin);
  const double usable_y = r.samples_y_ * (1 - 2 * camera.margin);
  const double extent_x = std::max(max_x - min_x, 1e-300);
  const double extent_y = std::max(max_y - min_y, 1e-300);
  r.scale_ = camera.zoom * std::min(usable_x / extent_x, usable_y / extent_y);
  r.center_ = {0.5 * (min_x + max_x), 0.5 * (min_y + max_y), 0};
  if (camera.focus) r.center_ = {Dot(*camera.focus, r.right_), Dot(*camera.focus, r.up_), 0};

  // Area-weighted vertex normals for smooth shading; the face orientation decides front or back.
  r.vertex_normals_.assign(positions.size(), Point3{0, 0, 0});
  r.front_facing_.resize(faces.size());
  for (std::size_t f = 0; f < faces.size(); ++f) {
    const auto& [a, b, c] = faces[f];
    const Point3 n = Cross(Sub(positions[b], positions[a]), Sub(positions[c], positions[a]));
    r.front_facing_[f] = Dot(n, r.eye_) > 0;
    for (std::uint32_t v : faces[f]) r.vertex_normals_[v] = Add(r.vertex_normals_[v], n);
  }
  for (Point3& n : r.vertex_normals_) n = Normalized(n);
  r.Rasterize();
  return r;
}

std::array<double, 2> MeshRenderer::Project(const Point3& p) const {
  const double x = Dot(p, right_) - center_[0];
  const double y = Dot(p, up_) - center_[1];
  return {0.5 * samples_x_ + scale_ * x, 0.5 * samples_y_ - scale_ * y};
}

double MeshRenderer::Depth(const Point3& p) const { return Dot(p, eye_); }

void MeshRenderer::Rasterize() {
  samples_.assign(static_cast<std::size_t>(samples_x_) * samples_y_,
                  Sample{-std::numeric_limits<float>::infinity(), -1, 0, 0});
  for (std::size_t f = 0; f < faces_.size(); ++f) {
    const auto& face = faces_[f];
    const std::array<double, 2> p0 = Project(positions_[face[0]]);
    const std::array<double, 2> p1 = Project(positions_[face[1]]);
    const std::array<double, 2> p2 = Project(positions_[face[2]]);
    const double z0 = Depth(positions_[face[0]]), z1 = Depth(positions_[face[1]]),
                 z2 = Depth(positions_[face[2]]);
    // Signed doubled area in screen space; faces seen edge-on cover no sample.
    const double area = (p1[0] - p0[0]) * (p2[1] - p0[1]) - (p1[1] - p0[1]) * (p2[0] - p0[0]);
    if (std::abs(area) < 1e-12) continue;
    const int x_begin = std::max(0, static_cast<int>(std::floor(std::min({p0[0], p1[0], p2[0]}))));
    const int x_end =
        std::min(samples_x_ - 1, static_cast<int>(std::ceil(std::max({p0[0], p1[0], p2[0]}))));
    const int y_begin = std::max(0, static_cast<int>(std::floor(std::min({p0[1], p1[1], p2[1]}))));
    const int y_end =
        std::min(samples_y_ - 1, static_cast<int>(std::ceil(std::max({p0[1], p1[1], p2[1]}))));
    const double inv_area = 1 / area;
    for (int y = y_begin; y <= y_end; ++y) {
      const double sy = y + 0.5;
      for (int x = x_begin; x <= x_end; ++x) {
        const double sx = x + 0.5;
        // Barycentric weights from the edge functions; a tiny negative tolerance closes cracks
        // along shared edges (a sample covered twice is resolved by the depth test).
        const double w1 =
            ((sx - p0[0]) * (p2[1] - p0[1]) - (sy - p0[1]) * (p2[0] - p0[0])) * inv_area;
        const double w2 =
            ((p1[0] - p0[0]) * (sy - p0[1]) - (p1[1] - p0[1]) * (sx - p0[0])) * inv_area;
        const double w0 = 1 - w1 - w2;
        constexpr double kTolerance = -1e-9;
        if (w0 < kTolerance || w1 < kTolerance || w2 < kTolerance) continue;
        const float depth = static_cast<float>(w0 * z0 + w1 * z1 + w2 * z2);
        Sample& sample = samples_[static_cast<std::size_t>(y) * samples_x_ + x];
        if (depth > sample.depth) {
          sample = {depth, static_cast<std::int32_t>(f), static_cast<float>(w1),
                    static_cast<float>(w2)};
        }
      }
    }
  }
}

MeshRenderer::Coverage MeshRenderer::coverage() const {
  Coverage c;
  for (const Sample& s : samples_) {
    if (s.face < 0) {
      ++c.background;
    } else if (front_facing_[s.face]) {
      ++c.front;
    } else {
      ++c.back;
    }
  }
  return c;
}

absl::StatusOr<RgbImage> MeshRenderer::RenderPanel(std::span<const double> field,
                                                   std::span<const std::uint8_t> highlight,
                                                   std::span<const VertexMarker> markers,
                                                   const PanelStyle& style,
                                                   std::span<const Polyline> polylines) const {
  for (std::size_t i = 0; i < polylines.size(); ++i) {
    for (const Point3& p : polylines[i].points) {
      if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) {
        return absl::InvalidArgumentError(absl::StrFormat("polyline %d has a non-finite point", i));
      }
    }
  }
  if (field.size() != positions_.size()) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "the field has %d values, but the mesh has %d vertices", field.size(), positions_.size()));
  }
  if (!highlight.empty() && highlight.size() != positions_.size()) {
    return absl::InvalidArgumentError(
        absl::StrFormat("the highlight mask has %d values, but the mesh has %d vertices",
                        highlight.size(), positions_.size()));
  }
  if (!(std::isfinite(style.value_min) && std::isfinite(style.value_max) &&
        style.value_max > style.value_min)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("the value range [%g, %g] is not a finite, non-empty interval",
                        style.value_min, style.value_max));
  }
  if (style.num_isolines < 0 || style.num_isolines > 1000) {
    return absl::InvalidArgumentError(
        absl::StrFormat("%d isolines is outside 0..1000", style.num_isolines));
  }
  for (const VertexMarker& m : markers) {
    if (m.vertex >= positions_.size()) {
      return absl::InvalidArgumentError(
          absl::StrFormat("marker vertex %d is out of range: the mesh has %d vertices", m.vertex,
                          positions_.size()));
    }
  }
  const int ss = options_.supersampling;
  const double range = style.value_max - style.value_min;
  const double spacing = style.num_isolines > 0 ? range / style.num_isolines : 0;
  const double half_line = 0.5 * style.isoline_width * ss;  // in supersamples

  // Per face: the field's gradient length in supersample pixels, constant under an orthographic
  // projection. A pixel lies on an isoline when its value is within half a line width (converted
  // to value units by that gradient) of a level: lines keep one width however dense the levels.
  std::vector<float> gradient(faces_.size(), 0);
  for (std::size_t f = 0; f < faces_.size(); ++f) {
    const auto& face = faces_[f];
    const std::array<double, 2> p0 = Project(positions_[face[0]]);
    const std::array<double, 2> p1 = Project(positions_[face[1]]);
    const std::array<double, 2> p2 = Project(positions_[face[2]]);
    const double e1x = p1[0] - p0[0], e1y = p1[1] - p0[1];
    const double e2x = p2[0] - p0[0], e2y = p2[1] - p0[1];
    const double det = e1x * e2y - e1y * e2x;
    const double d1 = field[face[1]] - field[face[0]], d2 = field[face[2]] - field[face[0]];
    if (std::abs(det) < 1e-12 || !std::isfinite(d1) || !std::isfinite(d2)) continue;
    const double gx = (d1 * e2y - d2 * e1y) / det;
    const double gy = (e1x * d2 - e2x * d1) / det;
    gradient[f] = static_cast<float>(std::hypot(gx, gy));
  }

  // The colour of one sample: lit surface colour, isoline or background.
  auto shade = [&](const Sample& s) -> Rgb {
    if (s.face < 0) return options_.background;
    const auto& face = faces_[s.face];
    const double w1 = s.w1, w2 = s.w2, w0 = 1 - w1 - w2;
    Point3 normal = Normalized(
        Add(Add(Scale(w0, vertex_normals_[face[0]]), Scale(w1, vertex_normals_[face[1]])),
            Scale(w2, vertex_normals_[face[2]])));
    const bool front = front_facing_[s.face];
    if (!front) normal = Scale(-1, normal);
    const double light = options_.ambient + options_.diffuse * std::max(0.0, Dot(normal, light_));
    Rgb base;
    if (!front) {
      base = options_.back_face;
    } else {
      const double f0 = field[face[0]], f1 = field[face[1]], f2 = field[face[2]];
      if (!std::isfinite(f0) || !std::isfinite(f1) || !std::isfinite(f2)) {
        base = options_.unreached;
      } else {
        const double value = w0 * f0 + w1 * f1 + w2 * f2;
        // The darkest sixth of viridis is left out: dark isolines must stay visible there.
        base = Viridis(0.15 + 0.85 * std::clamp((value - style.value_min) / range, 0.0, 1.0));
        if (!highlight.empty()) {
          const double h =
              w0 * highlight[face[0]] + w1 * highlight[face[1]] + w2 * highlight[face[2]];
          if (h > 0.5) base = Mix(base, options_.highlight, options_.highlight_strength);
        }
        if (spacing > 0 && gradient[s.face] > 0) {
          const double t = (value - style.value_min) / spacing;
          const double level = std::round(t);
          const bool inner_level = level >= 1 && level <= style.num_isolines - 1;
          const double distance = std::abs(t - level) * spacing / gradient[s.face];
          if (inner_level && distance < half_line) return style.isoline_color;
        }
      }
    }
    return {base[0] * light, base[1] * light, base[2] * light};
  };

  // Markers: a disc with a dark rim where the vertex is the visible surface (its depth matches
  // the z-buffer within a few samples' worth of model units).
  struct Disc {
    double x, y, inner, outer;
    Rgb color;
  };
  std::vector<Disc> discs;
  const double depth_tolerance = 4.0 / scale_;
  for (const VertexMarker& m : markers) {
    const std::array<double, 2> p = Project(positions_[m.vertex]);
    const int cx = static_cast<int>(std::floor(p[0])), cy = static_cast<int>(std::floor(p[1]));
    if (cx < 0 || cy < 0 || cx >= samples_x_ || cy >= samples_y_) continue;
    const Sample& at = samples_[static_cast<std::size_t>(cy) * samples_x_ + cx];
    if (at.face < 0 || Depth(positions_[m.vertex]) < at.depth - depth_tolerance) continue;
    discs.push_back({p[0], p[1], (m.radius - 1.5) * ss, m.radius * ss, m.color});
  }

  // Polylines: stamped into a per-sample overlay, a disc of their width every half sample
  // along each segment, where the point is the visible surface (as for markers). A path lies on
  // the surface, so its depth matches the z-buffer; across a hole (on its fill) it shows where
  // nothing is in front of it.
  std::vector<std::int32_t> overlay;
  if (!polylines.empty()) overlay.assign(samples_.size(), -1);
  for (std::size_t i = 0; i < polylines.size(); ++i) {
    const std::vector<Point3>& points = polylines[i].points;
    const double radius = polylines[i].width * ss / 2;
    const int reach = static_cast<int>(std::ceil(radius));
    for (std::size_t k = 1; k < points.size(); ++k) {
      const std::array<double, 2> a = Project(points[k - 1]), b = Project(points[k]);
      const int steps = 1 + static_cast<int>(2 * std::hypot(b[0] - a[0], b[1] - a[1]));
      for (int j = 0; j <= steps; ++j) {
        const double t = static_cast<double>(j) / steps;
        Point3 p;
        for (int c = 0; c < 3; ++c) p[c] = points[k - 1][c] + t * (points[k][c] - points[k - 1][c]);
        const double px = a[0] + t * (b[0] - a[0]), py = a[1] + t * (b[1] - a[1]);
        const int cx = static_cast<int>(std::floor(px)), cy = static_cast<int>(std::floor(py));
        if (cx < 0 || cy < 0 || cx >= samples_x_ || cy >= samples_y_) continue;
        const Sample& at = samples_[static_cast<std::size_t>(cy) * samples_x_ + cx];
        if (at.face >= 0 && Depth(p) < at.depth - depth_tolerance) continue;
        for (int dy = -reach; dy <= reach; ++dy) {
          for (int dx = -reach; dx <= reach; ++dx) {
            const int sx = cx + dx, sy = cy + dy;
            if (sx < 0 || sy < 0 || sx >= samples_x_ || sy >= samples_y_) continue;
            if (std::hypot(sx + 0.5 - px, sy + 0.5 - py) > radius) continue;
            overlay[static_cast<std::size_t>(sy) * samples_x_ + sx] = static_cast<std::int32_t>(i);
          }
        }
      }
    }
  }

  // Shade and box-filter down to pixels in one pass, so no full-resolution colour buffer.
  RgbImage image(options_.width, options_.height, options_.background);
  const double weight = 1.0 / (ss * ss);
  for (int y = 0; y < options_.height; ++y) {
    for (int x = 0; x < options_.width; ++x) {
      Rgb sum = {0, 0, 0};
      for (int dy = 0; dy < ss; ++dy) {
        for (int dx = 0; dx < ss; ++dx) {
          const int sx = x * ss + dx, sy = y * ss + dy;
          const std::size_t index = static_cast<std::size_t>(sy) * samples_x_ + sx;
          Rgb c = overlay.empty() || overlay[index] < 0 ? shade(samples_[index])
                                                        : polylines[overlay[index]].color;
          for (const Disc& d : discs) {
            const double r = std::hypot(sx + 0.5 - d.x, sy + 0.5 - d.y);
            if (r <= d.inner) {
              c = d.color;
            } else if (r <= d.outer) {
              c = {0.05, 0.05, 0.05};
            }
          }
          for (int k = 0; k < 3; ++k) sum[k] += c[k];
        }
      }
      const std::size_t o = (static_cast<std::size_t>(y) * options_.width + x) * 3;
      for (int k = 0; k < 3; ++k) image.pixels[o + k] = ToByte(sum[k] * weight);
    }
  }
  return image;
}

RgbImage ConcatenateHorizontally(std::span<const RgbImage> panels) {
  if (panels.empty()) return RgbImage();
  int width = 0;
  for (const RgbImage& p : panels) width += p.width;
  const int height = panels.front().height;
  RgbImage out(width, height, Rgb{1, 1, 1});
  int x0 = 0;
  for (const RgbImage& p : panels) {
    for (int y = 0; y < std::min(height, p.height); ++y) {
      std::copy_n(p.pixels.begin() + static_cast<std::size_t>(y) * p.width * 3, p.width * 3,
                  out.pixels.begin() + (static_cast<std::size_t>(y) * width + x0) * 3);
      // A thin grey rule between panels, so close-ups that fill their panels stay apart.
      if (x0 > 0) {
        std::fill_n(out.pixels.begin() + (static_cast<std::size_t>(y) * width + x0) * 3, 3,
                    std::uint8_t{160});
      }
    }
    x0 += p.width;
  }
  return out;
}

}  // namespace geodesic::cli
