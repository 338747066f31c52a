// The picture side: the software rasterizer on meshes with known projections, and
// `geodesic render` end to end, its PNG decoded by libpng.
#include <gtest/gtest.h>
#include <png.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "client/cli/bitmap_font.h"
#include "client/cli/mesh_renderer.h"
#include "client/cli/png_image.h"
#include "core/field_io.h"
#include "core/mesh_io.h"
#include "tests/analytic_meshes.h"

namespace geodesic {
namespace {

namespace fs = std::filesystem;
using cli::MeshRenderer;
using cli::PanelStyle;
using cli::Point3;
using cli::RenderCamera;
using cli::RenderOptions;
using cli::RgbImage;

struct PlainMesh {
  std::vector<Point3> positions;
  std::vector<std::array<std::uint32_t, 3>> faces;
};

PlainMesh ToPlain(const TriangleMesh& mesh) {
  PlainMesh out;
  for (const Vec3& p : mesh.positions()) out.positions.push_back({p.x, p.y, p.z});
  for (const Triangle& t : mesh.triangles()) out.faces.push_back({t[0], t[1], t[2]});
  return out;
}

int Brightness(const std::array<std::uint8_t, 3>& p) { return p[0] + p[1] + p[2]; }

int CountDifferentPixels(const RgbImage& a, const RgbImage& b) {
  int n = 0;
  for (int y = 0; y < a.height; ++y) {
    for (int x = 0; x < a.width; ++x) n += a.at(x, y) != b.at(x, y);
  }
  return n;
}

TEST(MeshRendererTest, FrontAndBackFacesFollowTheViewDirection) {
  // A unit square in z = 0 with counter-clockwise faces: its normal is +z.
  const PlainMesh square = ToPlain(analytic::MakeGrid(4, 4, 1.0));
  RenderOptions options;
  options.width = options.height = 40;
  RenderCamera front;
  front.view_direction = {0, 0, 1};
  absl::StatusOr<MeshRenderer> seen =
      MeshRenderer::Create(square.positions, square.faces, front, options);
  ASSERT_TRUE(seen.ok()) << seen.status();
  EXPECT_GT(seen->coverage().front, 0u);
  EXPECT_EQ(seen->coverage().back, 0u);

  RenderCamera behind;
  behind.view_direction = {0, 0, -1};
  absl::StatusOr<MeshRenderer> from_behind =
      MeshRenderer::Create(square.positions, square.faces, behind, options);
  ASSERT_TRUE(from_behind.ok()) << from_behind.status();
  EXPECT_EQ(from_behind->coverage().front, 0u);
  EXPECT_EQ(from_behind->coverage().back, seen->coverage().front);
}

TEST(MeshRendererTest, IsolinesSitAtTheirValues) {
  // Field = x on the unit square, seen face on with no margin: the square fills the panel, so
  // the isoline of value k/10 is the pixel column near k/10 of the width.
  const PlainMesh square = ToPlain(analytic::MakeGrid(10, 10, 1.0));
  std::vector<double> field;
  for (const Point3& p : square.positions) field.push_back(p[0]);
  RenderOptions options;
  options.width = options.height = 200;
  RenderCamera camera;
  camera.margin = 0;
  absl::StatusOr<MeshRenderer> renderer =
      MeshRenderer::Create(square.positions, square.faces, camera, options);
  ASSERT_TRUE(renderer.ok()) << renderer.status();
  PanelStyle style;
  style.value_min = 0;
  style.value_max = 1;
  style.num_isolines = 10;
  absl::StatusOr<RgbImage> image = renderer->RenderPanel(field, {}, {}, style);
  ASSERT_TRUE(image.ok()) << image.status();
  ASSERT_EQ(image->width, 200);
  ASSERT_EQ(image->height, 200);
  style.num_isolines = 0;
  absl::StatusOr<RgbImage> plain = renderer->RenderPanel(field, {}, {}, style);
  ASSERT_TRUE(plain.ok());

  // Along a row, the isolines darken the pixels within a line width of columns 20 k and leave
  // every other pixel exactly as without isolines.
  const int row = 100;
  std::vector<int> darkened;
  for (int x = 0; x < image->width; ++x) {
    const int with = Brightness(image->at(x, row)), without = Brightness(plain->at(x, row));
    if (with < without - 60) {
      darkened.push_back(x);
    } else {
      const int nearest = static_cast<int>(std::lround(x / 20.0)) * 20;
      if (std::abs(x - nearest) > 1) EXPECT_EQ(with, without) << "column " << x;
    }
  }
  for (int k = 1; k <= 9; ++k) {
    const int expected = 20 * k;
    EXPECT_TRUE(std::any_of(darkened.begin(), darkened.end(),
                            [&](int x) { return std::abs(x - expected) <= 1; }))
        << "no isoline near column " << expected;
  }
  for (int x : darkened) {
    const int nearest = static_cast<int>(std::lround(x / 20.0)) * 20;
    EXPECT_LE(std::abs(x - nearest), 1) << "darkened pixel at column " << x;
    EXPECT_NE(nearest, 0) << "the range ends carry no isoline";
    EXPECT_NE(nearest, 200) << "the range ends carry no isoline";
  }
}

TEST(MeshRendererTest, ZoomMagnifiesAboutTheFocus) {
  // The unit square fills the panel (no margin); zoom 2 about its corner (0, 0) leaves exactly
  // the upper-right quarter of the panel covered.
  const PlainMesh square = ToPlain(analytic::MakeGrid(4, 4, 1.0));
  RenderOptions options;
  options.width = options.height = 60;
  RenderCamera camera;
  camera.margin = 0;
  camera.zoom = 2;
  camera.focus = Point3{0, 0, 0};
  absl::StatusOr<MeshRenderer> renderer =
      MeshRenderer::Create(square.positions, square.faces, camera, options);
  ASSERT_TRUE(renderer.ok()) << renderer.status();
  const MeshRenderer::Coverage c = renderer->coverage();
  const std::size_t samples = c.front + c.back + c.background;
  EXPECT_EQ(c.front, samples / 4);
  const std::vector<double> field(square.positions.size(), 0.5);
  absl::StatusOr<RgbImage> image = renderer->RenderPanel(field, {}, {}, PanelStyle{});
  ASSERT_TRUE(image.ok());
  EXPECT_EQ(image->at(10, 10), (std::array<std::uint8_t, 3>{255, 255, 255}));  // upper left
  EXPECT_NE(image->at(45, 15), (std::array<std::uint8_t, 3>{255, 255, 255}));  // upper right
  EXPECT_EQ(image->at(45, 45), (std::array<std::uint8_t, 3>{255, 255, 255}));  // lower right
}

TEST(MeshRendererTest, DifferentFieldsGiveDifferentPixelsAndTheHoleShowsTheInside) {
  const TriangleMesh sphere = analytic::MakeIcosphere(4);
  // A hole facing the camera (+z): through it the far inside of the sphere is visible.
  absl::StatusOr<analytic::SubMesh> holed =
      analytic::RemoveFacesWhere(sphere, [](const Vec3& c) { return c.z > 0.8; });
  ASSERT_TRUE(holed.ok()) << holed.status();
  const PlainMesh mesh = ToPlain(holed->mesh);
  std::vector<double> from_pole, along_x;
  for (const Point3& p : mesh.positions) {
    from_pole.push_back(std::acos(std::clamp(-p[1], -1.0, 1.0)));
    along_x.push_back(p[0] + 1);
  }
  RenderOptions options;
  options.width = options.height = 120;
  absl::StatusOr<MeshRenderer> renderer =
      MeshRenderer::Create(mesh.positions, mesh.faces, RenderCamera{}, options);
  ASSERT_TRUE(renderer.ok()) << renderer.status();
  EXPECT_GT(renderer->coverage().back, renderer->coverage().front / 10);  // the inside shows

  PanelStyle style;
  style.value_max = 3.2;
  absl::StatusOr<RgbImage> a = renderer->RenderPanel(from_pole, {}, {}, style);
  absl::StatusOr<RgbImage> b = renderer->RenderPanel(along_x, {}, {}, style);
  absl::StatusOr<RgbImage> a_again = renderer->RenderPanel(from_pole, {}, {}, style);
  ASSERT_TRUE(a.ok() && b.ok() && a_again.ok());
  EXPECT_GT(CountDifferentPixels(*a, *b), 120 * 120 / 10);
  EXPECT_EQ(CountDifferentPixels(*a, *a_again), 0);  // deterministic

  // The centre pixel looks through the hole at the inside: neutral grey, not a viridis colour.
  const std::array<std::uint8_t, 3> centre = a->at(60, 60);
  EXPECT_NEAR(centre[0], centre[1], 8);
  EXPECT_NEAR(centre[1], centre[2], 8);

  // A highlight mask changes exactly the highlighted part.
  std::vector<std::uint8_t> mask(mesh.positions.size(), 0);
  for (std::size_t v = 0; v < mask.size(); ++v) mask[v] = mesh.positions[v][0] > 0.3;
  absl::StatusOr<RgbImage> tinted = renderer->RenderPanel(from_pole, mask, {}, style);
  ASSERT_TRUE(tinted.ok());
  int changed_left = 0, changed_right = 0;
  for (int y = 0; y < 120; ++y) {
    for (int x = 0; x < 120; ++x) {
      if (tinted->at(x, y) == a->at(x, y)) continue;
      (x < 60 ? changed_left : changed_right)++;
    }
  }
  EXPECT_EQ(changed_left, 0);
  EXPECT_GT(changed_right, 300);
}

TEST(MeshRendererTest, RejectsBadInputNamingIt) {
  const PlainMesh square = ToPlain(analytic::MakeGrid(2, 2, 1.0));
  absl::StatusOr<MeshRenderer> renderer =
      MeshRenderer::Create(square.positions, square.faces, RenderCamera{}, RenderOptions{});
  ASSERT_TRUE(renderer.ok());
  const std::vector<double> short_field(3, 0.0);
  absl::StatusOr<RgbImage> image = renderer->RenderPanel(short_field, {}, {}, PanelStyle{});
  EXPECT_EQ(image.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(image.status().message().find("3 values"), std::string::npos) << image.status();

  PlainMesh broken = square;
  broken.faces.push_back({0, 1, 99});
  absl::StatusOr<MeshRenderer> bad =
      MeshRenderer::Create(broken.positions, broken.faces, RenderCamera{}, RenderOptions{});
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(bad.status().message().find("vertex 99"), std::string::npos) << bad.status();

  RenderCamera zero;
  zero.view_direction = {0, 0, 0};
  EXPECT_FALSE(MeshRenderer::Create(square.positions, square.faces, zero, RenderOptions{}).ok());
  EXPECT_TRUE(cli::CheckDrawable("Ok label: (1.5 %) a-z/A-Z_0=9+?").ok());
  EXPECT_FALSE(cli::CheckDrawable("tab\there").ok());
}

// --- geodesic render, end to end --------------------------------------------------------------

class RenderCommandTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           (std::string("geodesic_render_") + info->name() + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string PathOf(const std::string& name) const { return (dir_ / name).string(); }

  // Runs the CLI with `args`; returns its exit status.
  int Run(const std::string& args) const {
    const std::string command =
        std::string(GEODESIC_CLI) + " " + args + " >" + PathOf("out") + " 2>" + PathOf("err");
    const int status = std::system(command.c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

  fs::path dir_;
};

// Decodes with libpng directly (not the project's reader), as any image viewer would.
struct DecodedPng {
  bool ok = false;
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;
};
DecodedPng DecodeWithLibpng(const std::string& path) {
  DecodedPng out;
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&image, path.c_str())) return out;
  image.format = PNG_FORMAT_RGB;
  out.rgb.resize(PNG_IMAGE_SIZE(image));
  out.ok = png_image_finish_read(&image, nullptr, out.rgb.data(), 0, nullptr) != 0;
  out.width = static_cast<int>(image.width);
  out.height = static_cast<int>(image.height);
  png_image_free(&image);
  return out;
}

TEST_F(RenderCommandTest, WritesOnePanelPerFieldAtTheRequestedSize) {
  const TriangleMesh sphere = analytic::MakeIcosphere(3);
  absl::StatusOr<analytic::SubMesh> holed =
      analytic::RemoveFacesWhere(sphere, [](const Vec3& c) { return c.x > 0.85; });
  ASSERT_TRUE(holed.ok());
  ASSERT_TRUE(WriteMesh(holed->mesh, PathOf("m.obj")).ok());
  std::vector<double> height, along_x;
  for (const Vec3& p : holed->mesh.positions()) {
    height.push_back(p.y + 1);
    along_x.push_back(p.x + 1);
  }
  ASSERT_TRUE(WriteField(PathOf("a.txt"), height).ok());
  ASSERT_TRUE(WriteField(PathOf("b.txt"), along_x).ok());

  ASSERT_EQ(Run("render " + PathOf("m.obj") + " --field " + PathOf("a.txt") + " --field " +
                PathOf("b.txt") + " --width 96 --height 64 --output " + PathOf("two.png")),
            0);
  const DecodedPng png = DecodeWithLibpng(PathOf("two.png"));
  ASSERT_TRUE(png.ok);
  EXPECT_EQ(png.width, 2 * 96);
  EXPECT_EQ(png.height, 64);
  // The same camera, different fields: the halves differ; and there is a mesh to see.
  int different = 0, non_background = 0;
  for (int y = 0; y < 64; ++y) {
    for (int x = 1; x < 96; ++x) {  // column 0 of the second panel is the dividing rule
      for (int c = 0; c < 3; ++c) {
        const std::size_t left = (static_cast<std::size_t>(y) * png.width + x) * 3 + c;
        different += png.rgb[left] != png.rgb[left + 96 * 3];
        non_background += png.rgb[left] != 255;
      }
    }
  }
  EXPECT_GT(different, 500);
  EXPECT_GT(non_background, 1000);

  // The same field twice: identical halves (one camera, no randomness), but for the grey rule
  // that starts the second panel.
  ASSERT_EQ(Run("render " + PathOf("m.obj") + " --field " + PathOf("a.txt") + " --field " +
                PathOf("a.txt") + " --width 50 --height 40 --view 1,0.2,0.3 --output " +
                PathOf("same.png")),
            0);
  const DecodedPng same = DecodeWithLibpng(PathOf("same.png"));
  ASSERT_TRUE(same.ok);
  ASSERT_EQ(same.width, 100);
  for (int y = 0; y < 40; ++y) {
    for (int x = 3; x < 50 * 3; ++x) {
      const std::size_t left = static_cast<std::size_t>(y) * 100 * 3 + x;
      ASSERT_EQ(same.rgb[left], same.rgb[left + 50 * 3]) << "row " << y << ", byte " << x;
    }
  }
}

TEST_F(RenderCommandTest, ExitStatusesFollowTheCliContract) {
  const TriangleMesh sphere = analytic::MakeIcosphere(2);
  ASSERT_TRUE(WriteMesh(sphere, PathOf("s.off")).ok());
  ASSERT_TRUE(WriteField(PathOf("f.txt"), std::vector<double>(sphere.num_vertices(), 1.0)).ok());
  ASSERT_TRUE(WriteField(PathOf("short.txt"), std::vector<double>(5, 1.0)).ok());
  const std::string mesh = PathOf("s.off");

  EXPECT_EQ(Run("render --help"), 0);
  EXPECT_EQ(Run("render " + mesh + " --output " + PathOf("x.png")), 2);  // no --field
  EXPECT_EQ(Run("render " + mesh + " --field " + PathOf("f.txt") + " --output " + PathOf("x.jpg")),
            2);
  EXPECT_EQ(Run("render " + mesh + " --field " + PathOf("f.txt") + " --view 1,2 --output " +
                PathOf("x.png")),
            2);
  EXPECT_EQ(Run("render " + mesh + " --field " + PathOf("f.txt") + " --width 5 --output " +
                PathOf("x.png")),
            2);
  // Mismatched field, missing field file, out-of-range marker: failures, and no image.
  EXPECT_EQ(
      Run("render " + mesh + " --field " + PathOf("short.txt") + " --output " + PathOf("x.png")),
      1);
  EXPECT_EQ(
      Run("render " + mesh + " --field " + PathOf("missing.txt") + " --output " + PathOf("x.png")),
      1);
  EXPECT_EQ(Run("render " + mesh + " --field " + PathOf("f.txt") + " --mark 100000 --output " +
                PathOf("x.png")),
            1);
  EXPECT_FALSE(fs::exists(PathOf("x.png")));
  // A constant field still renders (one colour).
  EXPECT_EQ(Run("render " + mesh + " --field " + PathOf("f.txt") +
                " --width 32 --height 32 "
                "--output " +
                PathOf("ok.png")),
            0);
  absl::StatusOr<RgbImage> read_back = cli::ReadPng(PathOf("ok.png"));
  ASSERT_TRUE(read_back.ok()) << read_back.status();
  EXPECT_EQ(read_back->width, 32);
}

}  // namespace
}  // namespace geodesic
