// geodesic render MESH --field FILE [--field FILE ...] --output OUT.png ...
//
// Loads the mesh and the fields, frames one camera on the mesh and draws one panel per field side
// by side (client/cli/mesh_renderer.h), with one colour range for all panels so that equal
// colours mean equal values, then writes the PNG with libpng.
#include "client/cli/render_command.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "client/cli/arguments.h"
#include "client/cli/bitmap_font.h"
#include "client/cli/mesh_renderer.h"
#include "client/cli/png_image.h"
#include "client/cli/progress.h"
#include "core/field_io.h"
#include "core/mesh_io.h"
#include "core/path_io.h"

namespace geodesic::cli {
namespace {

constexpr absl::string_view kRender = "geodesic render";
constexpr int kMaxPanels = 16;

// "x,y,z" -> a vector.
absl::StatusOr<Point3> ParseVector(absl::string_view text) {
  const std::vector<absl::string_view> parts = absl::StrSplit(text, ',');
  const absl::Status syntax =
      absl::InvalidArgumentError(absl::StrCat("'", text, "' is not X,Y,Z (three numbers)"));
  if (parts.size() != 3) return syntax;
  Point3 v;
  for (int k = 0; k < 3; ++k) {
    absl::StatusOr<double> value = ParseDouble(parts[k]);
    if (!value.ok() || !std::isfinite(*value)) return syntax;
    v[k] = *value;
  }
  return v;
}

// Labels sit at the top of each panel on a pale band, so they stay legible over the surface.
void DrawLabel(RgbImage& panel, const std::string& label) {
  if (label.empty()) return;
  const int scale = std::max(2, static_cast<int>(std::lround(panel.height / 200.0)));
  const int pad = 3 * scale;
  const int text_w = TextWidth(label, scale);
  const int box_w = std::min(panel.width, text_w + 2 * pad);
  const int box_h = 7 * scale + 2 * pad;
  const int x0 = std::max(0, (panel.width - box_w) / 2);
  const int y0 = pad;
  for (int y = y0; y < std::min(panel.height, y0 + box_h); ++y) {
    for (int x = x0; x < std::min(panel.width, x0 + box_w); ++x) {
      const std::size_t o = (static_cast<std::size_t>(y) * panel.width + x) * 3;
      for (int k = 0; k < 3; ++k) panel.pixels[o + k] = (panel.pixels[o + k] + 3 * 255) / 4;
    }
  }
  DrawText(panel, x0 + pad, y0 + pad, label, scale, Rgb{0.05, 0.05, 0.08});
}

}  // namespace

int RunRender(const GlobalOptions&, std::span<const std::string> args) {
  std::string mesh_path, output_path, shadow_path;
  std::vector<std::string> field_paths, labels, polyline_paths;
  std::vector<std::uint64_t> marks;
  RenderOptions options;
  RenderCamera camera;
  PanelStyle style;
  double min_value = 0, max_value = 0;
  std::uint64_t focus_vertex = 0;
  camera.view_direction = {0, 0, 1};
  camera.up = {0, 1, 0};

  ArgumentParser parser(
      std::string(kRender),
      "MESH --field FILE [--field FILE ...] --output OUT.png [--shadow FILE]\n"
      "       [--label TEXT ...] [--mark V ...] [--width W] [--height H] [--view X,Y,Z]\n"
      "       [--up X,Y,Z] [--zoom Z] [--focus V] [--isolines N] [--min-value A]\n"
      "       [--max-value B] [--path P.obj ...]",
      "Draws each field (one value per vertex, .txt or .npy as written by 'geodesic compute')\n"
      "on the mesh, one panel per --field, side by side with the same camera, and writes a PNG.\n"
      "The surface is lit (Lambert + ambient) and coloured with the viridis colour map over one\n"
      "value range shared by all panels (purple: low, yellow: high), with dark isolines at evenly\n"
      "spaced values. The inside of the surface, seen through holes, is light grey; faces\n"
      "touching an unreached ('inf') vertex are dark grey. --shadow tints in orange the\n"
      "vertices marked 1 in FILE (e.g. from 'geodesic compute --shadow-output') in every\n"
      "panel. The camera is orthographic: it looks at the mesh from direction --view and\n"
      "fits the mesh into the panel.\n"
      "The image is W * (number of fields) pixels wide and H high.");
  parser.AddPositional("MESH", "mesh file (.obj, .off, .ply or .stl)", &mesh_path);
  parser.AddFlag(
      "--field", "FILE", "per-vertex field to draw, one panel each (.txt or .npy)",
      [&](absl::string_view text) {
        if (text.empty()) return absl::InvalidArgumentError("the value is empty");
        field_paths.emplace_back(text);
        return absl::OkStatus();
      },
      /*required=*/true, /*repeatable=*/true);
  parser.AddString("--output", "OUT.png", "PNG output", &output_path, /*required=*/true);
  parser.AddString("--shadow", "FILE", "0/1 per vertex; the 1 region is tinted orange",
                   &shadow_path);
  parser.AddFlag(
      "--label", "TEXT",
      "caption of the next panel, in --field order (ASCII letters, digits, space and - . , : ( ) / "
      "% = + _ ?)",
      [&](absl::string_view text) {
        if (absl::Status status = CheckDrawable(text); !status.ok()) return status;
        labels.emplace_back(text);
        return absl::OkStatus();
      },
      /*required=*/false, /*repeatable=*/true);
  parser.AddFlag(
      "--path", "P.obj",
      "polylines to draw over the next panel, in --field order (e.g. from 'geodesic path'); "
      "one --path alone is drawn over every panel",
      [&](absl::string_view text) {
        if (text.empty()) return absl::InvalidArgumentError("the value is empty");
        polyline_paths.emplace_back(text);
        return absl::OkStatus();
      },
      /*required=*/false, /*repeatable=*/true);
  parser.AddFlag(
      "--mark", "V", "draw a red dot on vertex V where it is visible (e.g. the source)",
      [&](absl::string_view text) {
        absl::StatusOr<std::uint64_t> v = ParseUint64(text);
        if (!v.ok()) return v.status();
        marks.push_back(*v);
        return absl::OkStatus();
      },
      /*required=*/false, /*repeatable=*/true);
  parser.AddInt("--width", "W", "width of each panel in pixels, 16..4096 (default 600)",
                &options.width);
  parser.AddInt("--height", "H", "height in pixels, 16..4096 (default 600)", &options.height);
  parser.AddFlag("--view", "X,Y,Z", "direction from the mesh towards the eye (default 0,0,1)",
                 [&](absl::string_view text) {
                   absl::StatusOr<Point3> v = ParseVector(text);
                   if (!v.ok()) return v.status();
                   if ((*v)[0] == 0 && (*v)[1] == 0 && (*v)[2] == 0) {
                     return absl::InvalidArgumentError("the view direction is zero");
                   }
                   camera.view_direction = *v;
                   return absl::OkStatus();
                 });
  parser.AddFlag("--up", "X,Y,Z", "direction shown upwards (default 0,1,0)",
                 [&](absl::string_view text) {
                   absl::StatusOr<Point3> v = ParseVector(text);
                   if (!v.ok()) return v.status();
                   camera.up = *v;
                   return absl::OkStatus();
                 });
  parser.AddDouble("--zoom", "Z",
                   "magnification over the view that fits the whole mesh, in [1, 100] "
                   "(default 1)",
                   &camera.zoom);
  parser.AddUint64("--focus", "V", "vertex to centre the view on (default: the mesh's centre)",
                   &focus_vertex);
  parser.AddInt("--isolines", "N",
                "number of value intervals the isolines divide the range into, 0..200 (default "
                "20; 0: none)",
                &style.num_isolines);
  parser.AddDouble("--min-value", "A",
                   "low end of the colour range (default: the smallest finite value)", &min_value);
  parser.AddDouble("--max-value", "B",
                   "high end of the colour range (default: the largest finite value)", &max_value);
  absl::StatusOr<ArgumentParser::Outcome> outcome = parser.Parse(args);
  if (!outcome.ok()) return ReportUsageError(kRender, outcome.status(), parser.UsageLine());
  if (*outcome == ArgumentParser::Outcome::kHelpRequested) return kExitSuccess;

  auto usage = [&](std::string message) {
    return ReportUsageError(kRender, absl::InvalidArgumentError(message), parser.UsageLine());
  };
  if (field_paths.size() > kMaxPanels) {
    return usage(absl::StrCat(field_paths.size(), " fields given; at most ", kMaxPanels));
  }
  if (labels.size() > field_paths.size()) {
    return usage(absl::StrCat(labels.size(), " labels for ", field_paths.size(), " fields"));
  }
  if (options.width < 16 || options.width > 4096) {
    return usage(absl::StrCat("bad value for --width: ", options.width, " is not in 16..4096"));
  }
  if (options.height < 16 || options.height > 4096) {
    return usage(absl::StrCat("bad value for --height: ", options.height, " is not in 16..4096"));
  }
  if (style.num_isolines < 0 || style.num_isolines > 200) {
    return usage(
        absl::StrCat("bad value for --isolines: ", style.num_isolines, " is not in 0..200"));
  }
  if (!(camera.zoom >= 1 && camera.zoom <= 100)) {
    return usage(absl::StrCat("bad value for --zoom: ", camera.zoom, " is not in [1, 100]"));
  }
  if (!absl::EndsWithIgnoreCase(output_path, ".png")) {
    return usage(absl::StrCat("bad value for --output: '", output_path, "' does not end in .png"));
  }
  if (parser.WasGiven("--min-value") && parser.WasGiven("--max-value") &&
      !(max_value > min_value)) {
    return usage(absl::StrCat("--max-value ", max_value, " is not above --min-value ", min_value));
  }
  for (const absl::string_view flag : {"--min-value", "--max-value"}) {
    const double v = flag == "--min-value" ? min_value : max_value;
    if (parser.WasGiven(flag) && !std::isfinite(v)) {
      return usage(absl::StrCat("bad value for ", flag, ": ", v, " is not finite"));
    }
  }

  // Nine samples per pixel anti-alias well; very large panels get fewer, to bound memory
  // (16 bytes per sample).
  constexpr long kMaxSamples = 20'000'000;
  while (options.supersampling > 1 && static_cast<long>(options.width) * options.height *
                                              options.supersampling * options.supersampling >
                                          kMaxSamples) {
    --options.supersampling;
  }

  absl::StatusOr<TriangleMesh> mesh;
  {
    ProgressLine progress(absl::StrCat("loading mesh ", mesh_path));
    mesh = LoadMesh(mesh_path);
  }
  if (!mesh.ok()) return ReportFailure(kRender, mesh.status());
  const std::size_t n = mesh->num_vertices();

  std::vector<std::vector<double>> fields;
  for (const std::string& path : field_paths) {
    absl::StatusOr<std::vector<double>> field = ReadField(path);
    if (!field.ok()) return ReportFailure(kRender, field.status());
    if (field->size() != n) {
      return ReportFailure(kRender, absl::InvalidArgumentError(absl::StrFormat(
                                        "field %s has %d values, but mesh %s has %d vertices", path,
                                        field->size(), mesh_path, n)));
    }
    fields.push_back(*std::move(field));
  }
  std::vector<std::uint8_t> shadow;
  if (!shadow_path.empty()) {
    absl::StatusOr<std::vector<double>> mask = ReadField(shadow_path);
    if (!mask.ok()) return ReportFailure(kRender, mask.status());
    if (mask->size() != n) {
      return ReportFailure(kRender, absl::InvalidArgumentError(absl::StrFormat(
                                        "shadow %s has %d values, but mesh %s has %d vertices",
                                        shadow_path, mask->size(), mesh_path, n)));
    }
    shadow.resize(n);
    for (std::size_t v = 0; v < n; ++v) {
      const double m = (*mask)[v];
      if (m != 0 && m != 1) {
        return ReportFailure(kRender,
                             absl::InvalidArgumentError(absl::StrFormat(
                                 "shadow %s: line %d is %g, not 0 or 1", shadow_path, v + 1, m)));
      }
      shadow[v] = m == 1;
    }
  }
  std::vector<std::vector<Polyline>> panel_polylines;
  for (const std::string& path : polyline_paths) {
    absl::StatusOr<std::vector<std::vector<Vec3>>> lines = ReadPolylinesObj(path);
    if (!lines.ok()) return ReportFailure(kRender, lines.status());
    std::vector<Polyline>& panel = panel_polylines.emplace_back();
    for (const std::vector<Vec3>& line : *lines) {
      Polyline& polyline = panel.emplace_back();
      for (const Vec3& p : line) polyline.points.push_back({p.x, p.y, p.z});
    }
  }
  std::vector<VertexMarker> markers;
  for (std::uint64_t v : marks) {
    if (v >= n) {
      return ReportFailure(kRender, absl::InvalidArgumentError(absl::StrFormat(
                                        "--mark vertex %d is out of range: the mesh has %d "
                                        "vertices",
                                        v, n)));
    }
    markers.push_back({.vertex = static_cast<std::uint32_t>(v)});
  }

  if (parser.WasGiven("--focus")) {
    if (focus_vertex >= n) {
      return ReportFailure(kRender, absl::InvalidArgumentError(absl::StrFormat(
                                        "--focus vertex %d is out of range: the mesh has %d "
                                        "vertices",
                                        focus_vertex, n)));
    }
    const Vec3& p = mesh->position(static_cast<VertexId>(focus_vertex));
    camera.focus = Point3{p.x, p.y, p.z};
  }

  // One value range for all panels.
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const std::vector<double>& field : fields) {
    for (double value : field) {
      if (!std::isfinite(value)) continue;
      lo = std::min(lo, value);
      hi = std::max(hi, value);
    }
  }
  if (parser.WasGiven("--min-value")) lo = min_value;
  if (parser.WasGiven("--max-value")) hi = max_value;
  if (!std::isfinite(lo) || !std::isfinite(hi)) lo = 0, hi = 1;  // nothing finite to show
  if (!(hi > lo)) {
    if (parser.WasGiven("--min-value") || parser.WasGiven("--max-value")) {
      return usage(absl::StrFormat("the colour range [%g, %g] is empty", lo, hi));
    }
    hi = lo + 1;  // a constant field: one colour
  }
  style.value_min = lo;
  style.value_max = hi;

  std::vector<Point3> positions;
  positions.reserve(n);
  for (const Vec3& p : mesh->positions()) positions.push_back({p.x, p.y, p.z});
  std::vector<std::array<std::uint32_t, 3>> faces;
  faces.reserve(mesh->num_faces());
  for (const Triangle& t : mesh->triangles()) faces.push_back({t[0], t[1], t[2]});

  std::vector<RgbImage> panels;
  {
    ProgressLine progress("rendering");
    absl::StatusOr<MeshRenderer> renderer = MeshRenderer::Create(positions, faces, camera, options);
    if (!renderer.ok()) return ReportFailure(kRender, renderer.status());
    for (std::size_t i = 0; i < fields.size(); ++i) {
      std::span<const Polyline> polylines;
      if (panel_polylines.size() == 1) polylines = panel_polylines[0];
      if (panel_polylines.size() > 1 && i < panel_polylines.size()) polylines = panel_polylines[i];
      absl::StatusOr<RgbImage> panel =
          renderer->RenderPanel(fields[i], shadow, markers, style, polylines);
      if (!panel.ok()) return ReportFailure(kRender, panel.status());
      if (i < labels.size()) DrawLabel(*panel, labels[i]);
      panels.push_back(*std::move(panel));
    }
  }
  const RgbImage image = ConcatenateHorizontally(panels);
  if (absl::Status status = WritePng(output_path, image); !status.ok()) {
    return ReportFailure(kRender, status);
  }
  std::string summary;
  absl::StrAppendFormat(&summary, "mesh: %s (%d vertices, %d faces)\n", mesh_path, n,
                        mesh->num_faces());
  absl::StrAppendFormat(&summary, "panels: %d of %dx%d\n", panels.size(), options.width,
                        options.height);
  absl::StrAppendFormat(&summary, "value range: [%.9g, %.9g]", lo, hi);
  if (style.num_isolines > 0) {
    absl::StrAppendFormat(&summary, ", isolines every %.6g", (hi - lo) / style.num_isolines);
  }
  absl::StrAppendFormat(&summary, "\noutput: %s (%dx%d)\n", output_path, image.width, image.height);
  std::cout << summary;
  return kExitSuccess;
}

}  // namespace geodesic::cli
