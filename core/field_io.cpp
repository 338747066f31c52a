#include "core/field_io.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string_view>
#include <system_error>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/file_bytes.h"
#include "core/little_endian.h"
#include "core/status_macros.h"

namespace geodesic {
namespace {

// 17 significant digits: enough to read back the same double; +inf is "inf".
void AppendValue(std::string& out, double value) {
  char buffer[40];
  const auto [end, error] =
      std::to_chars(buffer, buffer + sizeof(buffer), value, std::chars_format::general, 17);
  out.append(buffer, error == std::errc() ? end : buffer);
}

std::string EncodeText(std::span<const double> values) {
  std::string out;
  out.reserve(24 * values.size());
  for (double v : values) {
    AppendValue(out, v);
    out += '\n';
  }
  return out;
}

std::string EncodeCsv(std::span<const double> values, std::string_view index_column) {
  std::string out = std::string(index_column) + ",distance\n";
  out.reserve(out.size() + 32 * values.size());
  for (std::size_t i = 0; i < values.size(); ++i) {
    out += std::to_string(i);
    out += ',';
    AppendValue(out, values[i]);
    out += '\n';
  }
  return out;
}

// NumPy format 1.0: magic, version, little-endian uint16 header length, then a Python dict
// literal padded with spaces and ended by '\n' so that the data starts on a 64-byte boundary.
// `shape` is "(n,)" or "(rows, columns)" (C order).
std::string EncodeNpy(std::span<const double> values, const std::string& shape) {
  std::string header =
      absl::StrFormat("{'descr': '<f8', 'fortran_order': False, 'shape': %s, }", shape);
  constexpr std::size_t kPreamble = 10;  // magic (6) + version (2) + header length (2)
  const std::size_t unpadded = kPreamble + header.size() + 1;
  header.append((64 - unpadded % 64) % 64, ' ');
  header += '\n';
  std::string out("\x93NUMPY\x01\x00", 8);
  AppendLittleEndian(out, static_cast<std::uint16_t>(header.size()));
  out += header;
  out.reserve(out.size() + 8 * values.size());
  for (double v : values) AppendLittleEndian(out, v);
  return out;
}

// Viridis (perceptually uniform, readable in grey scale and by colour-blind viewers), as its
// nine standard stops, interpolated linearly.
std::array<std::uint8_t, 3> Viridis(double t) {
  static constexpr std::array<std::array<std::uint8_t, 3>, 9> kStops = {{{0x44, 0x01, 0x54},
                                                                         {0x47, 0x2D, 0x7B},
                                                                         {0x3B, 0x52, 0x8B},
                                                                         {0x2C, 0x72, 0x8E},
                                                                         {0x21, 0x90, 0x8C},
                                                                         {0x27, 0xAD, 0x81},
                                                                         {0x5D, 0xC8, 0x63},
                                                                         {0xAA, 0xDC, 0x32},
                                                                         {0xFD, 0xE7, 0x25}}};
  t = std::clamp(t, 0.0, 1.0) * (kStops.size() - 1);
  const std::size_t i = std::min(static_cast<std::size_t>(t), kStops.size() - 2);
  const double w = t - static_cast<double>(i);
  std::array<std::uint8_t, 3> rgb;
  for (int c = 0; c < 3; ++c) {
    rgb[c] = static_cast<std::uint8_t>(std::lround((1 - w) * kStops[i][c] + w * kStops[i + 1][c]));
  }
  return rgb;
}

constexpr std::array<std::uint8_t, 3> kUnreachedGrey = {0x80, 0x80, 0x80};

std::string EncodePly(std::span<const double> values, const TriangleMesh& mesh) {
  std::string out = absl::StrFormat(
      "ply\nformat binary_little_endian 1.0\n"
      "comment distance: geodesic distance per vertex, inf where unreached (shown grey)\n"
      "element vertex %d\nproperty double x\nproperty double y\nproperty double z\n"
      "property double distance\nproperty uchar red\nproperty uchar green\n"
      "property uchar blue\nelement face %d\nproperty list uchar uint vertex_indices\n"
      "end_header\n",
      mesh.num_vertices(), mesh.num_faces());
  // The colour map spans the finite values.
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (double v : values) {
    if (std::isfinite(v)) {
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  }
  out.reserve(out.size() + 35 * mesh.num_vertices() + 13 * mesh.num_faces());
  for (std::size_t i = 0; i < values.size(); ++i) {
    const Vec3& p = mesh.position(static_cast<VertexId>(i));
    AppendLittleEndian(out, p.x);
    AppendLittleEndian(out, p.y);
    AppendLittleEndian(out, p.z);
    AppendLittleEndian(out, values[i]);
    const auto rgb = std::isfinite(values[i])
                         ? Viridis(hi > lo ? (values[i] - lo) / (hi - lo) : 0.0)
                         : kUnreachedGrey;
    for (std::uint8_t c : rgb) AppendLittleEndian(out, c);
  }
  for (const Triangle& t : mesh.triangles()) {
    AppendLittleEndian(out, std::uint8_t{3});
    for (VertexId v : t) AppendLittleEndian(out, static_cast<std::uint32_t>(v));
  }
  return out;
}

absl::StatusOr<std::vector<double>> DecodeText(const std::string& path, std::string_view text) {
  std::vector<double> values;
  std::size_t line_number = 0;
  std::size_t pos = 0;
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    ++line_number;
    while (!line.empty() && absl::ascii_isspace(static_cast<unsigned char>(line.front()))) {
      line.remove_prefix(1);
    }
    while (!line.empty() && absl::ascii_isspace(static_cast<unsigned char>(line.back()))) {
      line.remove_suffix(1);
    }
    if (line.empty()) continue;
    if (line.front() == '+') line.remove_prefix(1);
    double value = 0;
    const auto [parsed_end, error] = std::from_chars(line.data(), line.data() + line.size(), value);
    if (error != std::errc() || parsed_end != line.data() + line.size()) {
      return absl::InvalidArgumentError(
          absl::StrFormat("cannot parse '%s': line %d is not a number", path, line_number));
    }
    values.push_back(value);
  }
  return values;
}

// The value of key `key` in the npy header dict, as raw text (e.g. "'<f8'" or "(5,)").
std::string_view NpyHeaderValue(std::string_view header, std::string_view key) {
  for (const char quote : {'\'', '"'}) {
    const std::string needle = std::string(1, quote) + std::string(key) + quote;
    std::size_t at = header.find(needle);
    if (at == std::string_view::npos) continue;
    at = header.find(':', at + needle.size());
    if (at == std::string_view::npos) return {};
    ++at;
    while (at < header.size() && header[at] == ' ') ++at;
    std::size_t end = at;
    if (end < header.size() && header[end] == '(') {
      end = header.find(')', end);
      return end == std::string_view::npos ? std::string_view() : header.substr(at, end + 1 - at);
    }
    while (end < header.size() && header[end] != ',' && header[end] != '}') ++end;
    return header.substr(at, end - at);
  }
  return {};
}

absl::StatusOr<std::vector<double>> DecodeNpy(const std::string& path, std::string_view bytes) {
  auto bad = [&](std::string_view why) {
    return absl::InvalidArgumentError(absl::StrFormat("cannot parse '%s' as .npy: %s", path, why));
  };
  if (bytes.size() < 10 || bytes.substr(0, 6) != std::string_view("\x93NUMPY", 6)) {
    return bad("missing the \\x93NUMPY magic");
  }
  const auto major = static_cast<unsigned char>(bytes[6]);
  std::size_t header_length = 0, preamble = 0;
  if (major == 1) {
    header_length = static_cast<unsigned char>(bytes[8]) |
                    static_cast<std::size_t>(static_cast<unsigned char>(bytes[9])) << 8;
    preamble = 10;
  } else if (major == 2 || major == 3) {
    if (bytes.size() < 12) return bad("truncated header");
    for (int k = 3; k >= 0; --k) {
      header_length = header_length << 8 | static_cast<unsigned char>(bytes[8 + k]);
    }
    preamble = 12;
  } else {
    return bad(absl::StrFormat("unsupported format version %d", major));
  }
  if (bytes.size() - preamble < header_length) return bad("truncated header");
  const std::string_view header = bytes.substr(preamble, header_length);
  const std::string_view descr = NpyHeaderValue(header, "descr");
  bool big_endian = false;
  if (descr == "'<f8'" || descr == "\"<f8\"") {
    big_endian = false;
  } else if (descr == "'>f8'" || descr == "\">f8\"") {
    big_endian = true;
  } else {
    return bad(absl::StrFormat("dtype %s is not float64", std::string(descr)));
  }
  // Shape: a vector, or a matrix with one non-trivial dimension.
  std::string_view shape = NpyHeaderValue(header, "shape");
  if (shape.size() < 2 || shape.front() != '(' || shape.back() != ')') {
    return bad("missing shape");
  }
  shape = shape.substr(1, shape.size() - 2);
  std::uint64_t count = 1;
  int non_trivial = 0;
  while (!shape.empty()) {
    while (!shape.empty() && (shape.front() == ' ' || shape.front() == ',')) shape.remove_prefix(1);
    if (shape.empty()) break;
    std::uint64_t dim = 0;
    const auto [end, error] = std::from_chars(shape.data(), shape.data() + shape.size(), dim);
    if (error != std::errc()) return bad("unreadable shape");
    shape.remove_prefix(static_cast<std::size_t>(end - shape.data()));
    if (dim != 1) ++non_trivial;
    if (dim > (std::uint64_t{1} << 40)) return bad("shape too large");
    count *= dim;
  }
  if (non_trivial > 1) return bad("the array has more than one dimension");
  const std::string_view data = bytes.substr(preamble + header_length);
  if (data.size() != 8 * count) {
    return bad(absl::StrFormat("the header declares %d values (%d bytes) but %d data bytes follow",
                               count, 8 * count, data.size()));
  }
  std::vector<double> values(count);
  for (std::size_t i = 0; i < count; ++i) {
    unsigned char raw[8];
    std::memcpy(raw, data.data() + 8 * i, 8);
    if (big_endian != (std::endian::native == std::endian::big)) std::reverse(raw, raw + 8);
    std::memcpy(&values[i], raw, 8);
  }
  return values;
}

std::string LowerExtension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = absl::ascii_tolower(static_cast<unsigned char>(c));
  return ext;
}

}  // namespace

absl::StatusOr<FieldFormat> FieldFormatFromPath(const std::string& path) {
  const std::string ext = LowerExtension(path);
  if (ext == ".txt") return FieldFormat::kText;
  if (ext == ".csv") return FieldFormat::kCsv;
  if (ext == ".npy") return FieldFormat::kNpy;
  if (ext == ".ply") return FieldFormat::kPly;
  return absl::InvalidArgumentError(absl::StrFormat(
      "'%s': unsupported field format %s; supported formats are .txt, .csv, .npy, .ply", path,
      ext.empty() ? std::string("(no extension)") : absl::StrCat("'", ext, "'")));
}

absl::Status WriteMatrix(const std::string& path, std::size_t rows, std::size_t columns,
                         std::span<const double> values) {
  if (values.size() != rows * columns) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "a %d x %d matrix needs %d values, got %d", rows, columns, rows * columns, values.size()));
  }
  ASSIGN_OR_RETURN(const FieldFormat format, FieldFormatFromPath(path));
  if (format == FieldFormat::kNpy) {
    return WriteFileBytes(path, EncodeNpy(values, absl::StrFormat("(%d, %d)", rows, columns)));
  }
  if (format != FieldFormat::kCsv) {
    return absl::InvalidArgumentError(
        absl::StrFormat("'%s': a matrix is written as .npy or .csv", path));
  }
  std::string out;
  out.reserve(24 * values.size());
  for (std::size_t row = 0; row < rows; ++row) {
    for (std::size_t column = 0; column < columns; ++column) {
      if (column > 0) out += ',';
      AppendValue(out, values[row * columns + column]);
    }
    out += '\n';
  }
  return WriteFileBytes(path, out);
}

absl::Status WriteField(const std::string& path, std::span<const double> values,
                        const TriangleMesh* mesh, std::string_view index_column) {
  ASSIGN_OR_RETURN(const FieldFormat format, FieldFormatFromPath(path));
  switch (format) {
    case FieldFormat::kText:
      return WriteFileBytes(path, EncodeText(values));
    case FieldFormat::kCsv:
      return WriteFileBytes(path, EncodeCsv(values, index_column));
    case FieldFormat::kNpy:
      return WriteFileBytes(path, EncodeNpy(values, absl::StrFormat("(%d,)", values.size())));
    case FieldFormat::kPly:
      if (mesh == nullptr) {
        return absl::InvalidArgumentError(
            absl::StrFormat("cannot write '%s': a PLY field needs the mesh", path));
      }
      if (mesh->num_vertices() != values.size()) {
        return absl::InvalidArgumentError(absl::StrFormat(
            "cannot write '%s': the field has %d values but the mesh has %d vertices", path,
            values.size(), mesh->num_vertices()));
      }
      return WriteFileBytes(path, EncodePly(values, *mesh));
  }
  return absl::InternalError("unknown field format");
}

absl::Status WriteMask(const std::string& path, std::span<const std::uint8_t> mask) {
  std::string out;
  out.reserve(2 * mask.size());
  for (std::uint8_t m : mask) out += m != 0 ? "1\n" : "0\n";
  return WriteFileBytes(path, out);
}

absl::StatusOr<std::vector<double>> ReadField(const std::string& path) {
  const std::string ext = LowerExtension(path);
  if (ext != ".txt" && ext != ".npy") {
    return absl::InvalidArgumentError(absl::StrFormat(
        "'%s': cannot read field format %s; readable formats are .txt and .npy", path,
        ext.empty() ? std::string("(no extension)") : absl::StrCat("'", ext, "'")));
  }
  ASSIGN_OR_RETURN(const std::string bytes, ReadFileBytes(path));
  if (ext == ".txt") return DecodeText(path, bytes);
  return DecodeNpy(path, bytes);
}

}  // namespace geodesic
