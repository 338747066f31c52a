#include "core/mesh_io.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "tests/analytic_meshes.h"

namespace geodesic {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

namespace fs = std::filesystem;

// A fresh directory per test, removed afterwards.
class MeshIoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           (std::string("geodesic_mesh_io_") + info->name() + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string PathOf(const std::string& name) const { return (dir_ / name).string(); }
  std::string WriteFile(const std::string& name, const std::string& bytes) const {
    const std::string path = PathOf(name);
    std::ofstream(path, std::ios::binary) << bytes;
    return path;
  }
  static std::string ReadFile(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  }

  fs::path dir_;
};

std::string MessageOf(const absl::StatusOr<TriangleMesh>& mesh) {
  return std::string(mesh.status().message());
}

// Positions that need all 17 digits, a vertex no face uses, and a boundary.
TriangleMesh AwkwardMesh() {
  std::vector<Vec3> positions = {{0.1, 1.0 / 3.0, -2.5e-17},
                                 {1.0000000000000002, 0, 300.00000000000006},
                                 {-0.0, 12345.678901234567, 0},
                                 {7, 7, 7},  // isolated
                                 {0.3, -0.7, 3.14159265358979}};
  std::vector<Triangle> triangles = {{0, 1, 2}, {0, 2, 4}};
  absl::StatusOr<TriangleMesh> mesh = TriangleMesh::Create(positions, triangles);
  EXPECT_TRUE(mesh.ok()) << mesh.status();
  return *std::move(mesh);
}

void ExpectIdentical(const TriangleMesh& a, const TriangleMesh& b) {
  ASSERT_EQ(a.num_vertices(), b.num_vertices());
  ASSERT_EQ(a.num_faces(), b.num_faces());
  for (VertexId v = 0; v < a.num_vertices(); ++v) {
    // Bitwise equality: no rounding anywhere on the way, and -0 stays -0.
    for (auto coordinate : {&Vec3::x, &Vec3::y, &Vec3::z}) {
      EXPECT_EQ(std::bit_cast<std::uint64_t>(a.position(v).*coordinate),
                std::bit_cast<std::uint64_t>(b.position(v).*coordinate))
          << "vertex " << v;
    }
  }
  for (FaceId f = 0; f < a.num_faces(); ++f) EXPECT_EQ(a.triangle(f), b.triangle(f)) << f;
}

class RoundTripTest : public MeshIoTest, public ::testing::WithParamInterface<const char*> {};

TEST_P(RoundTripTest, ReloadsIdentically) {
  for (const TriangleMesh& mesh : {AwkwardMesh(), analytic::MakeIcosphere(2)}) {
    const std::string path = PathOf(std::string("mesh.") + GetParam());
    ASSERT_TRUE(WriteMesh(mesh, path).ok());
    absl::StatusOr<TriangleMesh> reloaded = LoadMesh(path);
    ASSERT_TRUE(reloaded.ok()) << reloaded.status();
    ExpectIdentical(mesh, *reloaded);

    // The same bytes through the in-memory entry point.
    absl::StatusOr<TriangleMesh> from_bytes = LoadMeshFromBytes(ReadFile(path), GetParam());
    ASSERT_TRUE(from_bytes.ok()) << from_bytes.status();
    ExpectIdentical(mesh, *from_bytes);
  }
}

INSTANTIATE_TEST_SUITE_P(Formats, RoundTripTest, ::testing::Values("obj", "off", "ply"));

TEST_F(MeshIoTest, StlRoundTripKeepsFacesWithFloatPositions) {
  const TriangleMesh mesh = analytic::MakeIcosphere(2);
  const std::string path = PathOf("sphere.stl");
  ASSERT_TRUE(WriteMesh(mesh, path).ok());
  EXPECT_EQ(fs::file_size(path), 84 + 50 * mesh.num_faces());
  absl::StatusOr<TriangleMesh> reloaded = LoadMesh(path);
  ASSERT_TRUE(reloaded.ok()) << reloaded.status();
  // Welding restores the shared vertices; they are numbered by first appearance.
  ASSERT_EQ(reloaded->num_vertices(), mesh.num_vertices());
  ASSERT_EQ(reloaded->num_faces(), mesh.num_faces());
  EXPECT_FALSE(reloaded->has_boundary());
  for (FaceId f = 0; f < mesh.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const Vec3& original = mesh.position(mesh.triangle(f)[k]);
      const Vec3& loaded = reloaded->position(reloaded->triangle(f)[k]);
      EXPECT_EQ(loaded.x, static_cast<double>(static_cast<float>(original.x)));
      EXPECT_EQ(loaded.y, static_cast<double>(static_cast<float>(original.y)));
      EXPECT_EQ(loaded.z, static_cast<double>(static_cast<float>(original.z)));
    }
  }
}

TEST_F(MeshIoTest, AsciiStlWeldsCornersAtTheSamePosition) {
  const std::string stl =
      "solid square\n"
      "  facet normal 0 0 1\n    outer loop\n"
      "      vertex 0 0 0\n      vertex 1 0 0\n      vertex 1 1 0\n"
      "    endloop\n  endfacet\n"
      "  facet normal 0 0 1\n    outer loop\n"
      "      vertex 0 0 0\n      vertex 1 1 0\n      vertex -0 1 0\n"
      "    endloop\n  endfacet\n"
      "endsolid square\n";
  absl::StatusOr<TriangleMesh> mesh = LoadMesh(WriteFile("square.stl", stl));
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  EXPECT_EQ(mesh->num_vertices(), 4u);
  EXPECT_EQ(mesh->num_faces(), 2u);
  EXPECT_EQ(mesh->triangle(1), (Triangle{0, 2, 3}));
  EXPECT_EQ(mesh->num_edges(), 5u);
}

TEST_F(MeshIoTest, TriangulatesPolygonsAsFans) {
  const std::string obj =
      "# a quad and a pentagon sharing an edge\n"
      "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\nv 2.5 0.5 0\nv 2 1 0\n"
      "f 1 2 3 4\n"
      "f 2 5 6 7 3\n";
  absl::StatusOr<TriangleMesh> mesh = LoadMesh(WriteFile("polygons.obj", obj));
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  ASSERT_EQ(mesh->num_faces(), 5u);
  EXPECT_EQ(mesh->triangle(0), (Triangle{0, 1, 2}));
  EXPECT_EQ(mesh->triangle(1), (Triangle{0, 2, 3}));
  EXPECT_EQ(mesh->triangle(2), (Triangle{1, 4, 5}));
  EXPECT_EQ(mesh->triangle(3), (Triangle{1, 5, 6}));
  EXPECT_EQ(mesh->triangle(4), (Triangle{1, 6, 2}));
}

TEST_F(MeshIoTest, ObjAcceptsRelativeIndicesAndAttributeSlashes) {
  const std::string obj =
      "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\n"
      "f -3/1/1 -2//1 -1/1\n"
      "v 1 1 0\n"
      "f 2/1 4/1/1 3//1\n";
  absl::StatusOr<TriangleMesh> mesh = LoadMesh(WriteFile("relative.obj", obj));
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  ASSERT_EQ(mesh->num_faces(), 2u);
  EXPECT_EQ(mesh->triangle(0), (Triangle{0, 1, 2}));
  EXPECT_EQ(mesh->triangle(1), (Triangle{1, 3, 2}));
}

TEST_F(MeshIoTest, ObjIndexOutOfRangeIsAnErrorNamingTheLine) {
  absl::StatusOr<TriangleMesh> mesh =
      LoadMesh(WriteFile("range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n"));
  EXPECT_EQ(mesh.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(MessageOf(mesh), AllOf(HasSubstr("range.obj"), HasSubstr("line 4"),
                                     HasSubstr("vertex 9"), HasSubstr("3 vertices")));
}

TEST_F(MeshIoTest, ObjFaceMayReferToVerticesDefinedLater) {
  absl::StatusOr<TriangleMesh> mesh =
      LoadMesh(WriteFile("forward.obj", "v 0 0 0\nf 1 2 3\nv 1 0 0\nv 0 1 0\n"));
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  EXPECT_EQ(mesh->triangle(0), (Triangle{0, 1, 2}));
}

TEST_F(MeshIoTest, ObjReportsTheFirstBadIndexInFileOrder) {
  absl::StatusOr<TriangleMesh> mesh =
      LoadMesh(WriteFile("order.obj", "v 0 0 0\nv 1 0 0\nf 1 2 5\nv 0 1 0\nf -9 1 2\n"));
  EXPECT_EQ(mesh.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(MessageOf(mesh), AllOf(HasSubstr("line 3"), HasSubstr("vertex 5")));
}

TEST_F(MeshIoTest, ObjRelativeIndexBeforeTheFirstVertexIsAnError) {
  absl::StatusOr<TriangleMesh> mesh =
      LoadMesh(WriteFile("negative.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n"));
  EXPECT_EQ(mesh.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(MessageOf(mesh), AllOf(HasSubstr("line 4"), HasSubstr("-4")));
}

TEST_F(MeshIoTest, ObjIndexZeroIsAnError) {
  absl::StatusOr<TriangleMesh> mesh =
      LoadMesh(WriteFile("zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n"));
  EXPECT_EQ(mesh.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(MessageOf(mesh), AllOf(HasSubstr("line 4"), HasSubstr("index 0")));
}

TEST_F(MeshIoTest, ObjFaceRepeatingAVertexReachesValidation) {
  // A reader that silently dropped this face would hide the problem from the user.
  absl::StatusOr<TriangleMesh> mesh =
      LoadMesh(WriteFile("repeat.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 4\n"));
  EXPECT_EQ(mesh.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(MessageOf(mesh),
              AllOf(HasSubstr("repeat.obj"), HasSubstr("face 1"), HasSubstr("repeats")));
}

TEST_F(MeshIoTest, ValidationErrorsAfterTriangulationSaySo) {
  absl::StatusOr<TriangleMesh> mesh =
      LoadMesh(WriteFile("quad.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 4 4\n"));
  EXPECT_EQ(mesh.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(MessageOf(mesh), HasSubstr("after splitting polygons"));
}

TEST_F(MeshIoTest, ObjUnparsableIndexIsAnError) {
  absl::StatusOr<TriangleMesh> mesh =
      LoadMesh(WriteFile("bad.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n"));
  EXPECT_EQ(mesh.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(MessageOf(mesh), AllOf(HasSubstr("cannot parse"), HasSubstr("as OBJ"),
                                     HasSubstr("line 4"), HasSubstr("'x'")));
}

TEST_F(MeshIoTest, ObjVertexWithTwoCoordinatesIsAnError) {
  absl::StatusOr<TriangleMesh> mesh = LoadMesh(WriteFile("short.obj", "v 0 0\n"));
  EXPECT_EQ(mesh.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(MessageOf(mesh), AllOf(HasSubstr("line 1"), HasSubstr("three numbers")));
}

TEST_F(MeshIoTest, NonManifoldFileIsRejectedNamingTheEdge) {
  const std::string off =
      "OFF\n5 3 0\n0 0 0\n1 0 0\n0 1 0\n0 -1 0\n0 0 1\n3 0 1 2\n3 1 0 3\n3 0 1 4\n";
  absl::StatusOr<TriangleMesh> mesh = LoadMesh(WriteFile("hinge.off", off));
  EXPECT_EQ(mesh.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(MessageOf(mesh), AllOf(HasSubstr("hinge.off"), HasSubstr("edge (0, 1)")));
}

TEST_F(MeshIoTest, OffWithCountsOnTheKeywordLineAndComments) {
  const std::string off =
      "OFF 4 2 0\n# comment\n0 0 0\n1 0 0\n1 1 0\n0 1 0 \n3 0 1 2 255 0 0\n3 0 2 3\n";
  absl::StatusOr<TriangleMesh> mesh = LoadMesh(WriteFile("square.off", off));
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  EXPECT_EQ(mesh->num_faces(), 2u);
}

TEST_F(MeshIoTest, TruncatedOffIsAnError) {
  absl::StatusOr<TriangleMesh> vertices =
      LoadMesh(WriteFile("few_vertices.off", "OFF\n4 2 0\n0 0 0\n1 0 0\n"));
  EXPECT_EQ(vertices.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(MessageOf(vertices), HasSubstr("2 of its 4 vertices"));

  absl::StatusOr<TriangleMesh> faces =
      LoadMesh(WriteFile("few_faces.off", "OFF\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n"));
  EXPECT_EQ(faces.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(MessageOf(faces), HasSubstr("1 of its 2 faces"));

  absl::StatusOr<TriangleMesh> corners =
      LoadMesh(WriteFile("few_corners.off", "OFF\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2\n"));
  EXPECT_EQ(corners.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(MessageOf(corners), HasSubstr("face 0"));
}

TEST_F(MeshIoTest, EmptyFileIsAnErrorInEveryFormat) {
  for (const std::string format : {"obj", "off", "ply", "stl"}) {
    absl::StatusOr<TriangleMesh> mesh = LoadMesh(WriteFile("empty." + format, ""));
    EXPECT_EQ(mesh.status().code(), absl::StatusCode::kInvalidArgument) << format;
    EXPECT_THAT(MessageOf(mesh), AllOf(HasSubstr("cannot parse"), HasSubstr("empty"))) << format;
    // The in-memory path too (a stream reader once allocated without bound here).
    absl::StatusOr<TriangleMesh> bytes = LoadMeshFromBytes("", format);
    EXPECT_EQ(bytes.status().code(), absl::StatusCode::kInvalidArgument) << format;
  }
}

TEST_F(MeshIoTest, HeaderOnlyOffBytesAreAnError) {
  absl::StatusOr<TriangleMesh> mesh = LoadMeshFromBytes("OFF\n", "off");
  EXPECT_EQ(mesh.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(MessageOf(mesh), HasSubstr("counts"));
}

TEST_F(MeshIoTest, GarbageIsAnErrorInEveryFormat) {
  std::mt19937 random(7);
  std::string garbage(4096, '\0');
  for (char& c : garbage) c = static_cast<char>(random());
  for (const std::string format : {"obj", "off", "ply", "stl"}) {
    absl::StatusOr<TriangleMesh> mesh = LoadMesh(WriteFile("garbage." + format, garbage));
    EXPECT_EQ(mesh.status().code(), absl::StatusCode::kInvalidArgument) << format;
    EXPECT_THAT(MessageOf(mesh), HasSubstr("cannot parse")) << format;
  }
}

TEST_F(MeshIoTest, TextWithoutFacesIsAnError) {
  absl::StatusOr<TriangleMesh> mesh = LoadMesh(WriteFile("points.obj", "v 0 0 0\nv 1 0 0\n"));
  EXPECT_EQ(mesh.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(MessageOf(mesh), HasSubstr("no faces"));
}

TEST_F(MeshIoTest, TruncatedBinaryPlyIsAnErrorAtEveryLength) {
  const std::string full_path = PathOf("full.ply");
  ASSERT_TRUE(WriteMesh(analytic::MakeIcosphere(1), full_path).ok());
  const std::string full = ReadFile(full_path);
  const std::size_t header_end = full.find("end_header\n") + std::strlen("end_header\n");
  // Every cut inside the body, and a few inside the header.
  for (std::size_t length = header_end - 20; length < full.size(); ++length) {
    absl::StatusOr<TriangleMesh> mesh = LoadMeshFromBytes(full.substr(0, length), "ply");
    ASSERT_EQ(mesh.status().code(), absl::StatusCode::kInvalidArgument) << length;
    EXPECT_THAT(MessageOf(mesh), HasSubstr("cannot parse the mesh data as PLY")) << length;
  }
  absl::StatusOr<TriangleMesh> cut = LoadMesh(WriteFile("cut.ply", full.substr(0, 600)));
  EXPECT_THAT(MessageOf(cut), AllOf(HasSubstr("cannot parse '"), HasSubstr("cut.ply' as PLY"),
                                    HasSubstr("ends inside element")));
}

TEST_F(MeshIoTest, PlyHeaderClaimingBillionsOfVerticesFailsFast) {
  const std::string ply =
      "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\n"
      "property float y\nproperty float z\nelement face 1\n"
      "property list uchar int vertex_indices\nend_header\n" +
      std::string(100, '\0');
  absl::StatusOr<TriangleMesh> mesh = LoadMeshFromBytes(ply, "ply");
  EXPECT_EQ(mesh.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(MessageOf(mesh), HasSubstr("vertex"));
}

TEST_F(MeshIoTest, AsciiPlyWithExtraPropertiesAndElements) {
  const std::string ply =
      "ply\nformat ascii 1.0\ncomment made by hand\n"
      "element vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
      "property uchar red\nproperty list uchar float extra\n"
      "element face 1\nproperty uchar flags\nproperty list uchar int vertex_indices\n"
      "element edge 1\nproperty int vertex1\nproperty int vertex2\n"
      "end_header\n"
      "0 0 0 255 0\n1 0 0 255 2 0.5 0.5\n1 1 0 0 0\n0 1 0 0 1 9\n"
      "7 4 0 1 2 3\n"
      "0 1\n";
  absl::StatusOr<TriangleMesh> mesh = LoadMesh(WriteFile("extras.ply", ply));
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  EXPECT_EQ(mesh->num_vertices(), 4u);
  ASSERT_EQ(mesh->num_faces(), 2u);
  EXPECT_EQ(mesh->position(2), (Vec3{1, 1, 0}));
  EXPECT_EQ(mesh->triangle(1), (Triangle{0, 2, 3}));
}

TEST_F(MeshIoTest, TruncatedAsciiPlyIsAnError) {
  const std::string ply =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty double x\nproperty double y\n"
      "property double z\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n"
      "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  absl::StatusOr<TriangleMesh> mesh = LoadMesh(WriteFile("short.ply", ply));
  EXPECT_EQ(mesh.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(MessageOf(mesh), HasSubstr("record 1 of 2"));
}

TEST_F(MeshIoTest, BigEndianBinaryPly) {
  auto big_endian = [](auto value) {
    std::string bytes(sizeof(value), '\0');
    std::memcpy(bytes.data(), &value, sizeof(value));
    if constexpr (std::endian::native == std::endian::little) {
      std::reverse(bytes.begin(), bytes.end());
    }
    return bytes;
  };
  std::string ply =
      "ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty float x\n"
      "property float y\nproperty float z\nelement face 1\n"
      "property list uchar ushort vertex_indices\nend_header\n";
  for (float c : {0.f, 0.f, 0.f, 2.f, 0.f, 0.f, 0.f, 0.5f, -1.f}) ply += big_endian(c);
  ply += '\3';
  for (std::uint16_t i : {0, 1, 2}) ply += big_endian(i);
  absl::StatusOr<TriangleMesh> mesh = LoadMeshFromBytes(ply, "PLY");
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  EXPECT_EQ(mesh->position(1), (Vec3{2, 0, 0}));
  EXPECT_EQ(mesh->position(2), (Vec3{0, 0.5, -1}));
  EXPECT_EQ(mesh->triangle(0), (Triangle{0, 1, 2}));
}

TEST_F(MeshIoTest, PlyFaceIndexOutOfRangeIsAnError) {
  const std::string ply =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty double x\nproperty double y\n"
      "property double z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
      "0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n";
  absl::StatusOr<TriangleMesh> mesh = LoadMesh(WriteFile("range.ply", ply));
  EXPECT_EQ(mesh.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(MessageOf(mesh), AllOf(HasSubstr("face 0"), HasSubstr("vertex 3")));
}

// Regression (found by the mesh_ply fuzz target under UBSan): an ASCII list length beyond
// int64's range was converted to an integer before being checked, which is undefined.
TEST_F(MeshIoTest, AsciiPlyListLengthBeyondAnyIntegerIsAnError) {
  for (const std::string length : {"1e30", "3.5e29", "9223372036854775808", "-1", "2.5", "nan"}) {
    const std::string ply =
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty double x\nproperty double y\n"
        "property double z\nelement face 1\nproperty list uchar int vertex_indices\n"
        "end_header\n0 0 0\n1 0 0\n0 1 0\n" +
        length + " 0 1 2\n";
    absl::StatusOr<TriangleMesh> mesh = LoadMeshFromBytes(ply, "ply");
    EXPECT_EQ(mesh.status().code(), absl::StatusCode::kInvalidArgument) << length;
    EXPECT_THAT(MessageOf(mesh), HasSubstr("invalid list length")) << length;
  }
}

// Regression (a timeout found by the mesh_ply fuzz target): an element without properties
// declaring 10^15 records made the reader loop 10^15 times over nothing.
TEST_F(MeshIoTest, PlyElementWithoutPropertiesAndAHugeCountIsSkipped) {
  for (const std::string format : {"ascii", "binary_little_endian"}) {
    std::string ply = "ply\nformat " + format +
                      " 1.0\nelement marker 2147483646666666\nelement vertex 3\n"
                      "property uchar x\nproperty uchar y\nproperty uchar z\nelement face 1\n"
                      "property list uchar uchar vertex_indices\nend_header\n";
    ply += format == "ascii" ? std::string("0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")
                             : std::string("\0\0\0\1\0\0\0\1\0\3\0\1\2", 13);
    absl::StatusOr<TriangleMesh> mesh = LoadMeshFromBytes(ply, "ply");
    ASSERT_TRUE(mesh.ok()) << format << ": " << mesh.status();
    EXPECT_EQ(mesh->num_vertices(), 3u);
    EXPECT_EQ(mesh->num_faces(), 1u);
  }
}

TEST_F(MeshIoTest, TruncatedBinaryStlIsAnError) {
  const std::string path = PathOf("sphere.stl");
  ASSERT_TRUE(WriteMesh(analytic::MakeIcosphere(0), path).ok());
  const std::string full = ReadFile(path);
  absl::StatusOr<TriangleMesh> mesh = LoadMesh(WriteFile("cut.stl", full.substr(0, 500)));
  EXPECT_EQ(mesh.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(MessageOf(mesh), AllOf(HasSubstr("as STL"), HasSubstr("declares 20 triangles")));
}

TEST_F(MeshIoTest, NonexistentFileIsNotFound) {
  const std::string path = PathOf("missing.obj");
  absl::StatusOr<TriangleMesh> mesh = LoadMesh(path);
  EXPECT_EQ(mesh.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(MessageOf(mesh),
              AllOf(HasSubstr("cannot open '" + path + "'"), HasSubstr("No such file")));
}

TEST_F(MeshIoTest, UnsupportedExtensionListsTheSupportedOnes) {
  for (const std::string name : {"mesh.xyz", "mesh"}) {
    absl::StatusOr<TriangleMesh> mesh = LoadMesh(WriteFile(name, "v 0 0 0\n"));
    EXPECT_EQ(mesh.status().code(), absl::StatusCode::kInvalidArgument) << name;
    EXPECT_THAT(MessageOf(mesh),
                AllOf(HasSubstr(".obj"), HasSubstr(".off"), HasSubstr(".ply"), HasSubstr(".stl")))
        << name;
  }
  EXPECT_EQ(LoadMeshFromBytes("v 0 0 0", "xyz").status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(WriteMesh(analytic::MakeIcosphere(0), PathOf("out.xyz")).code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_FALSE(fs::exists(PathOf("out.xyz")));
}

TEST(MeshFormatTest, SupportedFormats) {
  EXPECT_TRUE(IsSupportedMeshFormat("obj"));
  EXPECT_TRUE(IsSupportedMeshFormat("OFF"));
  EXPECT_TRUE(IsSupportedMeshFormat("ply"));
  EXPECT_TRUE(IsSupportedMeshFormat("stl"));
  EXPECT_FALSE(IsSupportedMeshFormat("gltf"));
  EXPECT_FALSE(IsSupportedMeshFormat(""));
}

TEST_F(MeshIoTest, WriteToMissingDirectoryIsAnError) {
  const absl::Status status = WriteMesh(analytic::MakeIcosphere(0), PathOf("no/such/dir/mesh.obj"));
  EXPECT_FALSE(status.ok());
  EXPECT_THAT(std::string(status.message()), HasSubstr("cannot write"));
}

TEST(SharedMeshesTest, LoadsMaxPlanck) {
  absl::StatusOr<TriangleMesh> mesh = LoadMesh(GEODESIC_DATA_DIR "/max_planck.obj");
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  EXPECT_EQ(mesh->num_vertices(), 5272u);
  EXPECT_EQ(mesh->num_faces(), 10540u);
  EXPECT_FALSE(mesh->has_boundary());
}

TEST(SharedMeshesTest, LoadsBunny) {
  absl::StatusOr<TriangleMesh> mesh = LoadMesh(GEODESIC_DATA_DIR "/bunny.obj");
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  EXPECT_EQ(mesh->num_vertices(), 14290u);
  EXPECT_EQ(mesh->num_faces(), 28576u);
  EXPECT_FALSE(mesh->has_boundary());
}

}  // namespace
}  // namespace geodesic
