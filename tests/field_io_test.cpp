#include "core/field_io.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "tests/analytic_meshes.h"

namespace geodesic {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::StartsWith;

namespace fs = std::filesystem;

constexpr double kInf = std::numeric_limits<double>::infinity();

class FieldIoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           (std::string("geodesic_field_io_") + info->name() + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string PathOf(const std::string& name) const { return (dir_ / name).string(); }
  static std::string ReadFile(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  }
  std::string WriteFile(const std::string& name, const std::string& bytes) const {
    const std::string path = PathOf(name);
    std::ofstream(path, std::ios::binary) << bytes;
    return path;
  }

  fs::path dir_;
};

const std::vector<double> kValues = {0.0, 1.5, kInf, 0.1, 2.0 / 3.0};

TEST_F(FieldIoTest, TextHasOneValuePerLineWithInf) {
  const std::string path = PathOf("d.txt");
  ASSERT_TRUE(WriteField(path, kValues).ok());
  EXPECT_EQ(ReadFile(path), "0\n1.5\ninf\n0.10000000000000001\n0.66666666666666663\n");
}

TEST_F(FieldIoTest, CsvHasHeaderAndVertexIndex) {
  const std::string path = PathOf("d.csv");
  ASSERT_TRUE(WriteField(path, kValues).ok());
  EXPECT_EQ(ReadFile(path),
            "vertex,distance\n0,0\n1,1.5\n2,inf\n3,0.10000000000000001\n4,0.66666666666666663\n");
}

TEST_F(FieldIoTest, NpyHeaderAndData) {
  const std::string path = PathOf("d.npy");
  ASSERT_TRUE(WriteField(path, kValues).ok());
  const std::string bytes = ReadFile(path);
  ASSERT_GE(bytes.size(), 10u);
  EXPECT_EQ(bytes.substr(0, 8), std::string("\x93NUMPY\x01\x00", 8));
  const std::size_t header_length = static_cast<unsigned char>(bytes[8]) |
                                    static_cast<std::size_t>(static_cast<unsigned char>(bytes[9]))
                                        << 8;
  EXPECT_EQ((10 + header_length) % 64, 0u);
  const std::string header = bytes.substr(10, header_length);
  EXPECT_THAT(header, AllOf(StartsWith("{"), HasSubstr("'descr': '<f8'"),
                            HasSubstr("'fortran_order': False"), HasSubstr("'shape': (5,)")));
  EXPECT_EQ(header.back(), '\n');
  ASSERT_EQ(bytes.size(), 10 + header_length + 8 * kValues.size());
  for (std::size_t i = 0; i < kValues.size(); ++i) {
    double value;
    std::memcpy(&value, bytes.data() + 10 + header_length + 8 * i, 8);  // host is little-endian
    EXPECT_EQ(std::bit_cast<std::uint64_t>(value), std::bit_cast<std::uint64_t>(kValues[i]));
  }
}

TEST_F(FieldIoTest, PlyCarriesDistanceAndColours) {
  const TriangleMesh grid = analytic::MakeGrid(2, 1, 1.0);  // 6 vertices, 4 faces
  const std::vector<double> values = {0.0, 0.5, 1.0, kInf, 0.25, 0.75};
  const std::string path = PathOf("d.ply");
  ASSERT_TRUE(WriteField(path, values, &grid).ok());
  const std::string bytes = ReadFile(path);
  const std::size_t header_end = bytes.find("end_header\n");
  ASSERT_NE(header_end, std::string::npos);
  const std::string header = bytes.substr(0, header_end);
  EXPECT_THAT(header,
              AllOf(StartsWith("ply\nformat binary_little_endian 1.0\n"),
                    HasSubstr("element vertex 6\n"), HasSubstr("property double distance\n"),
                    HasSubstr("property uchar red\n"), HasSubstr("property uchar green\n"),
                    HasSubstr("property uchar blue\n"), HasSubstr("element face 4\n")));
  const std::size_t body = header_end + std::strlen("end_header\n");
  constexpr std::size_t kVertexRecord = 4 * 8 + 3;
  ASSERT_EQ(bytes.size(), body + 6 * kVertexRecord + 4 * (1 + 3 * 4));
  auto record = [&](int v) { return bytes.data() + body + v * kVertexRecord; };
  auto colour = [&](int v) {
    const auto* p = reinterpret_cast<const unsigned char*>(record(v) + 32);
    return std::vector<int>{p[0], p[1], p[2]};
  };
  for (int v = 0; v < 6; ++v) {
    double xyzd[4];
    std::memcpy(xyzd, record(v), sizeof(xyzd));
    EXPECT_EQ(xyzd[0], grid.position(v).x);
    EXPECT_EQ(xyzd[1], grid.position(v).y);
    EXPECT_EQ(std::bit_cast<std::uint64_t>(xyzd[3]), std::bit_cast<std::uint64_t>(values[v]));
  }
  // Viridis ends at the smallest and largest finite values; unreached vertices grey.
  EXPECT_EQ(colour(0), (std::vector<int>{0x44, 0x01, 0x54}));
  EXPECT_EQ(colour(2), (std::vector<int>{0xFD, 0xE7, 0x25}));
  EXPECT_EQ(colour(3), (std::vector<int>{0x80, 0x80, 0x80}));
  EXPECT_EQ(colour(1), (std::vector<int>{0x21, 0x90, 0x8C}));  // the middle stop
  // Brightness rises with distance.
  auto luma = [&](int v) {
    const auto c = colour(v);
    return 0.299 * c[0] + 0.587 * c[1] + 0.114 * c[2];
  };
  EXPECT_LT(luma(0), luma(4));
  EXPECT_LT(luma(4), luma(1));
  EXPECT_LT(luma(1), luma(5));
  EXPECT_LT(luma(5), luma(2));
}

TEST_F(FieldIoTest, PlyNeedsAMatchingMesh) {
  const TriangleMesh grid = analytic::MakeGrid(1, 1, 1.0);
  const absl::Status no_mesh = WriteField(PathOf("a.ply"), kValues);
  EXPECT_EQ(no_mesh.code(), absl::StatusCode::kInvalidArgument);
  const absl::Status mismatch = WriteField(PathOf("b.ply"), kValues, &grid);
  EXPECT_EQ(mismatch.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(mismatch.message()),
              AllOf(HasSubstr("5 values"), HasSubstr("4 vertices")));
}

TEST_F(FieldIoTest, MaskIsZeroOrOnePerLine) {
  const std::vector<std::uint8_t> mask = {1, 0, 7, 0};
  const std::string path = PathOf("mask.txt");
  ASSERT_TRUE(WriteMask(path, mask).ok());
  EXPECT_EQ(ReadFile(path), "1\n0\n1\n0\n");
}

TEST_F(FieldIoTest, FormatFromPath) {
  EXPECT_EQ(*FieldFormatFromPath("a/b.txt"), FieldFormat::kText);
  EXPECT_EQ(*FieldFormatFromPath("b.CSV"), FieldFormat::kCsv);
  EXPECT_EQ(*FieldFormatFromPath("b.npy"), FieldFormat::kNpy);
  EXPECT_EQ(*FieldFormatFromPath("b.ply"), FieldFormat::kPly);
  const absl::StatusOr<FieldFormat> bad = FieldFormatFromPath("b.xyz");
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(bad.status().message()), HasSubstr(".xyz"));
  EXPECT_EQ(WriteField(PathOf("b.xyz"), kValues).code(), absl::StatusCode::kInvalidArgument);
}

TEST_F(FieldIoTest, ReadFieldRoundTripsTextAndNpy) {
  for (const std::string name : {"r.txt", "r.npy"}) {
    const std::string path = PathOf(name);
    ASSERT_TRUE(WriteField(path, kValues).ok());
    absl::StatusOr<std::vector<double>> read = ReadField(path);
    ASSERT_TRUE(read.ok()) << read.status();
    ASSERT_EQ(read->size(), kValues.size()) << name;
    for (std::size_t i = 0; i < kValues.size(); ++i) {
      EXPECT_EQ(std::bit_cast<std::uint64_t>((*read)[i]), std::bit_cast<std::uint64_t>(kValues[i]))
          << name << " value " << i;
    }
  }
}

TEST_F(FieldIoTest, ReadFieldErrors) {
  const absl::StatusOr<std::vector<double>> bad_line =
      ReadField(WriteFile("bad.txt", "1\n2\nfoo\n"));
  EXPECT_EQ(bad_line.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(bad_line.status().message()), HasSubstr("line 3"));

  const std::string float32_npy = std::string("\x93NUMPY\x01\x00\x46\x00", 10) +
                                  "{'descr': '<f4', 'fortran_order': False, 'shape': (1,), }" +
                                  std::string(12, ' ') + "\n" + std::string(4, '\0');
  const absl::StatusOr<std::vector<double>> wrong_dtype =
      ReadField(WriteFile("f4.npy", float32_npy));
  EXPECT_EQ(wrong_dtype.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(wrong_dtype.status().message()), HasSubstr("float64"));

  const std::string full = PathOf("full.npy");
  ASSERT_TRUE(WriteField(full, kValues).ok());
  const std::string bytes = ReadFile(full);
  const absl::StatusOr<std::vector<double>> truncated =
      ReadField(WriteFile("cut.npy", bytes.substr(0, bytes.size() - 3)));
  EXPECT_EQ(truncated.status().code(), absl::StatusCode::kInvalidArgument);

  EXPECT_EQ(ReadField(PathOf("missing.txt")).status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(ReadField(PathOf("x.csv")).status().code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace geodesic
