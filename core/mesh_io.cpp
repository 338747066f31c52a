#include "core/mesh_io.h"

#include <algorithm>
#include <bit>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <unordered_map>
#include <utility>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/escaping.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "core/file_bytes.h"
#include "core/little_endian.h"
#include "core/status_macros.h"

// NOTE: the readers below are our own rather than OpenMesh's. OpenMesh 9.0's readers hand
// coordinates to importers as float only (BaseImporter::set_point takes a Vec3f), silently drop
// OBJ faces with a repeated or unparsable index ("f 1 2 2", "f 1 2 x"), return success with
// uninitialised indices for a truncated OFF file, drop the faces of a truncated ASCII PLY, and
// allocate without bound when the OFF reader is given an empty stream. A service that loads
// uploaded bytes needs every polygon of the file, in double precision, and a precise error for
// anything malformed, so each format is parsed strictly here.

namespace geodesic {
namespace {

constexpr std::string_view kSupportedFormats = ".obj, .off, .ply, .stl";

// ---------------------------------------------------------------------------------------------
// Polygon soup: what a file says, before triangulation and validation.

struct PolygonSoup {
  std::vector<Vec3> positions;
  // Polygon p has corners corners[start[p]] .. corners[start[p + 1] - 1], already checked to be
  // in [0, positions.size()).
  std::vector<VertexId> corners;
  std::vector<std::size_t> start = {0};

  std::size_t num_polygons() const { return start.size() - 1; }
  void ClosePolygon() { start.push_back(corners.size()); }
};

// A short, printable rendering of untrusted text for error messages.
std::string Quote(std::string_view text) {
  constexpr std::size_t kMaxShown = 24;
  const std::string_view head = text.substr(0, kMaxShown);
  std::string shown = absl::CHexEscape(absl::string_view(head.data(), head.size()));
  if (text.size() > kMaxShown) shown += "...";
  return absl::StrCat("'", shown, "'");
}

bool IsSpace(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f';
}

// Splits `line` into whitespace-separated tokens (appending to `tokens`, which is cleared).
void Tokenize(std::string_view line, std::vector<std::string_view>& tokens) {
  tokens.clear();
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && IsSpace(line[i])) ++i;
    const std::size_t begin = i;
    while (i < line.size() && !IsSpace(line[i])) ++i;
    if (i > begin) tokens.push_back(line.substr(begin, i - begin));
  }
}

// Without leading and trailing white space.
std::string_view StripSpace(std::string_view text) {
  while (!text.empty() && IsSpace(text.front())) text.remove_prefix(1);
  while (!text.empty() && IsSpace(text.back())) text.remove_suffix(1);
  return text;
}

bool ParseDouble(std::string_view token, double& value) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  const auto [end, error] = std::from_chars(token.data(), token.data() + token.size(), value);
  return error == std::errc() && end == token.data() + token.size();
}

bool ParseInt(std::string_view token, std::int64_t& value) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  const auto [end, error] = std::from_chars(token.data(), token.data() + token.size(), value);
  return error == std::errc() && end == token.data() + token.size();
}

// Iterates over the lines of a text, numbering them from 1, without the line terminator.
class LineReader {
 public:
  explicit LineReader(std::string_view text) : text_(text) {}

  bool Next(std::string_view& line) {
    if (pos_ >= text_.size()) return false;
    std::size_t end = text_.find('\n', pos_);
    if (end == std::string_view::npos) end = text_.size();
    line = text_.substr(pos_, end - pos_);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos_ = end + 1;
    ++line_number_;
    return true;
  }
  std::size_t line_number() const { return line_number_; }
  std::size_t remaining_bytes() const { return pos_ >= text_.size() ? 0 : text_.size() - pos_; }

 private:
  std::string_view text_;
  std::size_t pos_ = 0;
  std::size_t line_number_ = 0;
};

// Reserves at most what the remaining input could possibly hold, so a header that lies about
// its counts cannot make us allocate gigabytes.
template <typename T>
void ReserveAtMost(std::vector<T>& v, std::uint64_t declared, std::uint64_t possible) {
  v.reserve(static_cast<std::size_t>(std::min(declared, possible)));
}

// ---------------------------------------------------------------------------------------------
// OBJ: "v x y z [w | r g b]" and "f a b c ..." with 1-based or negative (relative) indices; the
// index may be followed by "/texture/normal". Other statements are ignored.

absl::Status ParseObj(std::string_view text, PolygonSoup& soup) {
  LineReader reader(text);
  std::string_view line;
  std::vector<std::string_view> tokens;
  // Positive indices may refer to vertices defined later in the file, so the vertices are
  // counted first; that way the first bad index in the file is the one reported.
  std::int64_t total_vertices = 0;
  for (LineReader counter(text); counter.Next(line);) {
    const std::string_view content = StripSpace(line);
    if (content.size() >= 2 && content[0] == 'v' && IsSpace(content[1])) ++total_vertices;
  }
  soup.positions.reserve(static_cast<std::size_t>(total_vertices));
  while (reader.Next(line)) {
    if (const std::size_t hash = line.find('#'); hash != std::string_view::npos) {
      line = line.substr(0, hash);
    }
    Tokenize(line, tokens);
    if (tokens.empty()) continue;
    const std::string_view keyword = tokens[0];
    const std::size_t line_number = reader.line_number();
    if (keyword == "v") {
      Vec3 p;
      if (tokens.size() < 4 || !ParseDouble(tokens[1], p.x) || !ParseDouble(tokens[2], p.y) ||
          !ParseDouble(tokens[3], p.z)) {
        return absl::InvalidArgumentError(absl::StrFormat(
            "line %d: a vertex needs three numbers, got %s", line_number, Quote(line)));
      }
      soup.positions.push_back(p);
    } else if (keyword == "f") {
      if (tokens.size() < 4) {
        return absl::InvalidArgumentError(absl::StrFormat(
            "line %d: a face needs at least 3 vertices, got %d", line_number, tokens.size() - 1));
      }
      for (std::size_t t = 1; t < tokens.size(); ++t) {
        const std::string_view vertex_token = tokens[t].substr(0, tokens[t].find('/'));
        std::int64_t index = 0;
        if (!ParseInt(vertex_token, index)) {
          return absl::InvalidArgumentError(
              absl::StrFormat("line %d: %s is not a vertex index", line_number, Quote(tokens[t])));
        }
        const auto defined = static_cast<std::int64_t>(soup.positions.size());
        std::int64_t resolved = 0;
        if (index > 0) {
          resolved = index - 1;
          if (resolved >= total_vertices) {
            return absl::InvalidArgumentError(
                absl::StrFormat("line %d: face references vertex %d, but the file has %d vertices",
                                line_number, index, total_vertices));
          }
        } else if (index < 0) {
          resolved = defined + index;  // -1 is the latest vertex
          if (resolved < 0) {
            return absl::InvalidArgumentError(absl::StrFormat(
                "line %d: relative vertex index %d reaches before the first vertex (only %d "
                "vertices are defined so far)",
                line_number, index, defined));
          }
        } else {
          return absl::InvalidArgumentError(absl::StrFormat(
              "line %d: vertex index 0 is invalid (OBJ indices start at 1)", line_number));
        }
        if (resolved >= static_cast<std::int64_t>(kInvalidIndex)) {
          return absl::InvalidArgumentError(
              absl::StrFormat("line %d: vertex index %d is too large", line_number, index));
        }
        soup.corners.push_back(static_cast<VertexId>(resolved));
      }
      soup.ClosePolygon();
    } else {
      // Everything else (vt, vn, g, o, s, usemtl, mtllib, l, p, curves, vendor extensions) has
      // no bearing on the surface. A keyword that is not even a word means this is not OBJ.
      const bool is_word = std::all_of(keyword.begin(), keyword.end(), [](char c) {
        return absl::ascii_isalnum(static_cast<unsigned char>(c)) || c == '_';
      });
      if (!is_word) {
        return absl::InvalidArgumentError(
            absl::StrFormat("line %d: unexpected %s", line_number, Quote(keyword)));
      }
    }
  }
  return absl::OkStatus();
}

// ---------------------------------------------------------------------------------------------
// OFF: optional "[ST][C][N]OFF" keyword, "V F E" counts, V vertex lines (x y z, extra values
// ignored), F face lines "n i0 .. i(n-1)" (0-based, a trailing colour ignored). '#' comments.

absl::Status ParseOff(std::string_view text, PolygonSoup& soup) {
  LineReader reader(text);
  std::string_view line;
  std::vector<std::string_view> tokens;
  // Next line with content, tokenized; false at the end of the text.
  auto next_tokens = [&]() {
    while (reader.Next(line)) {
      if (const std::size_t hash = line.find('#'); hash != std::string_view::npos) {
        line = line.substr(0, hash);
      }
      Tokenize(line, tokens);
      if (!tokens.empty()) return true;
    }
    return false;
  };

  if (!next_tokens()) return absl::InvalidArgumentError("the file is empty");
  // Index of the first count in `tokens`: the counts follow the keyword on its line, or stand
  // on the next line, or (keyword omitted) open the file.
  std::size_t first_count = 0;
  const std::string_view keyword = tokens[0];
  if (keyword.size() >= 3 && keyword.substr(keyword.size() - 3) == "OFF") {
    const std::string_view prefix = keyword.substr(0, keyword.size() - 3);
    if (prefix.find_first_not_of("STCN") != std::string_view::npos) {
      return absl::InvalidArgumentError(
          absl::StrFormat("unsupported OFF variant %s", Quote(keyword)));
    }
    if (tokens.size() > 1 && tokens[1] == "BINARY") {
      return absl::InvalidArgumentError("binary OFF is not supported; use ASCII OFF or PLY");
    }
    if (tokens.size() > 1) {
      first_count = 1;
    } else if (!next_tokens()) {
      return absl::InvalidArgumentError("the file ends before the vertex and face counts");
    }
  } else {
    std::int64_t count = 0;
    if (!ParseInt(keyword, count)) {
      return absl::InvalidArgumentError(
          absl::StrFormat("line %d: expected 'OFF', got %s", reader.line_number(), Quote(keyword)));
    }
  }
  std::int64_t num_vertices = 0, num_faces = 0;
  if (tokens.size() < first_count + 2 || !ParseInt(tokens[first_count], num_vertices) ||
      !ParseInt(tokens[first_count + 1], num_faces) || num_vertices < 0 || num_faces < 0 ||
      num_vertices >= static_cast<std::int64_t>(kInvalidIndex) ||
      num_faces >= static_cast<std::int64_t>(kInvalidIndex)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("line %d: expected vertex, face and edge counts, got %s",
                        reader.line_number(), Quote(line)));
  }
  // Each vertex line takes at least 6 bytes ("0 0 0\n"), each face line at least 8.
  ReserveAtMost(soup.positions, num_vertices, reader.remaining_bytes() / 6);
  for (std::int64_t v = 0; v < num_vertices; ++v) {
    if (!next_tokens()) {
      return absl::InvalidArgumentError(
          absl::StrFormat("the file ends after %d of its %d vertices", v, num_vertices));
    }
    Vec3 p;
    if (tokens.size() < 3 || !ParseDouble(tokens[0], p.x) || !ParseDouble(tokens[1], p.y) ||
        !ParseDouble(tokens[2], p.z)) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "line %d: vertex %d needs three numbers, got %s", reader.line_number(), v, Quote(line)));
    }
    soup.positions.push_back(p);
  }
  ReserveAtMost(soup.start, num_faces + 1, reader.remaining_bytes() / 8 + 1);
  for (std::int64_t f = 0; f < num_faces; ++f) {
    if (!next_tokens()) {
      return absl::InvalidArgumentError(
          absl::StrFormat("the file ends after %d of its %d faces", f, num_faces));
    }
    std::int64_t n = 0;
    if (!ParseInt(tokens[0], n) || n < 3 || static_cast<std::size_t>(n) + 1 > tokens.size()) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "line %d: face %d must be a corner count of at least 3 followed by that many "
          "indices, got %s",
          reader.line_number(), f, Quote(line)));
    }
    for (std::int64_t k = 1; k <= n; ++k) {
      std::int64_t index = 0;
      if (!ParseInt(tokens[k], index)) {
        return absl::InvalidArgumentError(absl::StrFormat("line %d: %s is not a vertex index",
                                                          reader.line_number(), Quote(tokens[k])));
      }
      if (index < 0 || index >= num_vertices) {
        return absl::InvalidArgumentError(
            absl::StrFormat("line %d: face %d references vertex %d, but the file has %d vertices",
                            reader.line_number(), f, index, num_vertices));
      }
      soup.corners.push_back(static_cast<VertexId>(index));
    }
    soup.ClosePolygon();
  }
  return absl::OkStatus();
}

// ---------------------------------------------------------------------------------------------
// PLY: ASCII, binary little endian and binary big endian. The "vertex" element must have x, y,
// z; the "face" element a list "vertex_indices" (or "vertex_index"). Other elements and
// properties are read past.

enum class PlyType { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

std::optional<PlyType> PlyTypeFromName(std::string_view name) {
  if (name == "char" || name == "int8") return PlyType::kInt8;
  if (name == "uchar" || name == "uint8") return PlyType::kUint8;
  if (name == "short" || name == "int16") return PlyType::kInt16;
  if (name == "ushort" || name == "uint16") return PlyType::kUint16;
  if (name == "int" || name == "int32") return PlyType::kInt32;
  if (name == "uint" || name == "uint32") return PlyType::kUint32;
  if (name == "float" || name == "float32") return PlyType::kFloat32;
  if (name == "double" || name == "float64") return PlyType::kFloat64;
  return std::nullopt;
}

std::size_t PlyTypeSize(PlyType type) {
  switch (type) {
    case PlyType::kInt8:
    case PlyType::kUint8:
      return 1;
    case PlyType::kInt16:
    case PlyType::kUint16:
      return 2;
    case PlyType::kInt32:
    case PlyType::kUint32:
    case PlyType::kFloat32:
      return 4;
    case PlyType::kFloat64:
      return 8;
  }
  return 0;
}

bool IsIntegerType(PlyType type) { return type != PlyType::kFloat32 && type != PlyType::kFloat64; }

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::kFloat32;  // the value type (for lists, of the items)
  bool is_list = false;
  PlyType count_type = PlyType::kUint8;
};

struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  std::vector<PlyProperty> properties;
};

enum class PlyEncoding { kAscii, kBinaryLittleEndian, kBinaryBigEndian };

// Reads the values of a PLY body one at a time, in ASCII or binary, tracking truncation.
class PlyValueReader {
 public:
  PlyValueReader(std::string_view body, PlyEncoding encoding) : body_(body), encoding_(encoding) {}

  // False when the data ends (or, in ASCII, when a token is not a number).
  bool Read(PlyType type, double& value) {
    if (encoding_ == PlyEncoding::kAscii) return ReadAscii(value);
    const std::size_t size = PlyTypeSize(type);
    if (body_.size() - pos_ < size) return false;
    unsigned char bytes[8];
    std::memcpy(bytes, body_.data() + pos_, size);
    pos_ += size;
    const bool file_is_little = encoding_ == PlyEncoding::kBinaryLittleEndian;
    if (file_is_little != (std::endian::native == std::endian::little)) {
      std::reverse(bytes, bytes + size);
    }
    value = Decode(type, bytes);
    return true;
  }

  std::size_t remaining_bytes() const { return body_.size() - pos_; }
  // The token that failed to parse in ASCII (empty at the end of the data).
  std::string_view bad_token() const { return bad_token_; }

 private:
  bool ReadAscii(double& value) {
    while (pos_ < body_.size() && IsSpace(body_[pos_])) ++pos_;
    const std::size_t begin = pos_;
    while (pos_ < body_.size() && !IsSpace(body_[pos_])) ++pos_;
    const std::string_view token = body_.substr(begin, pos_ - begin);
    if (token.empty()) return false;
    if (!ParseDouble(token, value)) {
      bad_token_ = token;
      return false;
    }
    return true;
  }

  static double Decode(PlyType type, const unsigned char* bytes) {
    switch (type) {
      case PlyType::kInt8:
        return static_cast<double>(static_cast<std::int8_t>(bytes[0]));
      case PlyType::kUint8:
        return static_cast<double>(bytes[0]);
      case PlyType::kInt16:
        return static_cast<double>(Load<std::int16_t>(bytes));
      case PlyType::kUint16:
        return static_cast<double>(Load<std::uint16_t>(bytes));
      case PlyType::kInt32:
        return static_cast<double>(Load<std::int32_t>(bytes));
      case PlyType::kUint32:
        return static_cast<double>(Load<std::uint32_t>(bytes));
      case PlyType::kFloat32:
        return static_cast<double>(Load<float>(bytes));
      case PlyType::kFloat64:
        return Load<double>(bytes);
    }
    return 0;
  }
  template <typename T>
  static T Load(const unsigned char* bytes) {
    T value;
    std::memcpy(&value, bytes, sizeof(T));
    return value;
  }

  std::string_view body_;
  PlyEncoding encoding_;
  std::size_t pos_ = 0;
  std::string_view bad_token_;
};

absl::Status ParsePly(std::string_view data, PolygonSoup& soup) {
  if (data.empty()) return absl::InvalidArgumentError("the file is empty");
  LineReader header(data);
  std::string_view line;
  std::vector<std::string_view> tokens;
  if (!header.Next(line) || StripSpace(line) != "ply") {
    return absl::InvalidArgumentError("the file does not start with 'ply'");
  }
  std::optional<PlyEncoding> encoding;
  std::vector<PlyElement> elements;
  bool header_ended = false;
  while (header.Next(line)) {
    Tokenize(line, tokens);
    if (tokens.empty()) continue;
    const std::string_view keyword = tokens[0];
    const std::size_t line_number = header.line_number();
    auto bad_line = [&]() {
      return absl::InvalidArgumentError(
          absl::StrFormat("header line %d: cannot read %s", line_number, Quote(line)));
    };
    if (keyword == "comment" || keyword == "obj_info") continue;
    if (keyword == "format") {
      if (tokens.size() < 2) return bad_line();
      if (tokens[1] == "ascii") {
        encoding = PlyEncoding::kAscii;
      } else if (tokens[1] == "binary_little_endian") {
        encoding = PlyEncoding::kBinaryLittleEndian;
      } else if (tokens[1] == "binary_big_endian") {
        encoding = PlyEncoding::kBinaryBigEndian;
      } else {
        return absl::InvalidArgumentError(
            absl::StrFormat("header line %d: unknown format %s", line_number, Quote(tokens[1])));
      }
    } else if (keyword == "element") {
      std::int64_t count = 0;
      if (tokens.size() != 3 || !ParseInt(tokens[2], count) || count < 0) return bad_line();
      elements.push_back({std::string(tokens[1]), static_cast<std::uint64_t>(count), {}});
    } else if (keyword == "property") {
      if (elements.empty()) {
        return absl::InvalidArgumentError(
            absl::StrFormat("header line %d: a property before any element", line_number));
      }
      PlyProperty property;
      if (tokens.size() == 5 && tokens[1] == "list") {
        const auto count_type = PlyTypeFromName(tokens[2]);
        const auto item_type = PlyTypeFromName(tokens[3]);
        if (!count_type || !item_type || !IsIntegerType(*count_type)) return bad_line();
        property = {std::string(tokens[4]), *item_type, true, *count_type};
      } else if (tokens.size() == 3) {
        const auto type = PlyTypeFromName(tokens[1]);
        if (!type) return bad_line();
        property = {std::string(tokens[2]), *type, false, PlyType::kUint8};
      } else {
        return bad_line();
      }
      elements.back().properties.push_back(std::move(property));
    } else if (keyword == "end_header") {
      header_ended = true;
      break;
    } else {
      return absl::InvalidArgumentError(
          absl::StrFormat("header line %d: unexpected %s", line_number, Quote(keyword)));
    }
  }
  if (!header_ended) return absl::InvalidArgumentError("the header has no 'end_header' line");
  if (!encoding) return absl::InvalidArgumentError("the header has no 'format' line");

  // Locate the vertex coordinates and the face index lists.
  const PlyElement* vertex_element = nullptr;
  std::array<int, 3> coordinate_property = {-1, -1, -1};
  const PlyElement* face_element = nullptr;
  int index_property = -1;
  for (const PlyElement& element : elements) {
    if (element.name == "vertex" && vertex_element == nullptr) {
      vertex_element = &element;
      for (int p = 0; p < static_cast<int>(element.properties.size()); ++p) {
        const PlyProperty& property = element.properties[p];
        const int axis = property.name == "x"   ? 0
                         : property.name == "y" ? 1
                         : property.name == "z" ? 2
                                                : -1;
        if (axis < 0) continue;
        if (property.is_list) {
          return absl::InvalidArgumentError(
              absl::StrFormat("vertex property '%s' is a list", property.name));
        }
        coordinate_property[axis] = p;
      }
    } else if (element.name == "face" && face_element == nullptr) {
      face_element = &element;
      for (int p = 0; p < static_cast<int>(element.properties.size()); ++p) {
        const PlyProperty& property = element.properties[p];
        if (property.name != "vertex_indices" && property.name != "vertex_index") continue;
        if (!property.is_list || !IsIntegerType(property.type)) {
          return absl::InvalidArgumentError(
              absl::StrFormat("face property '%s' must be a list of integers", property.name));
        }
        index_property = p;
        break;
      }
    }
  }
  if (vertex_element == nullptr) {
    return absl::InvalidArgumentError("the header declares no 'vertex' element");
  }
  for (int axis = 0; axis < 3; ++axis) {
    if (coordinate_property[axis] < 0) {
      return absl::InvalidArgumentError(
          absl::StrFormat("the 'vertex' element has no property '%c'", "xyz"[axis]));
    }
  }
  if (vertex_element->count >= kInvalidIndex) {
    return absl::InvalidArgumentError("too many vertices for 32-bit indices");
  }
  if (face_element != nullptr && index_property < 0) {
    return absl::InvalidArgumentError("the 'face' element has no 'vertex_indices' list property");
  }
  const std::uint64_t num_vertices = vertex_element->count;

  const std::size_t body_offset = data.size() - header.remaining_bytes();
  PlyValueReader reader(data.substr(body_offset), *encoding);
  const bool binary = *encoding != PlyEncoding::kAscii;
  for (const PlyElement& element : elements) {
    // A record needs at least this many bytes (binary) or values (ASCII).
    std::uint64_t min_record = 0;
    for (const PlyProperty& property : element.properties) {
      min_record +=
          binary ? PlyTypeSize(property.is_list ? property.count_type : property.type) : 1;
    }
    const std::uint64_t possible =
        min_record == 0 ? element.count
                        : reader.remaining_bytes() / (binary ? min_record : 2 * min_record) + 1;
    if (binary && min_record > 0 && element.count > reader.remaining_bytes() / min_record) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "the data ends inside element '%s': %d records need at least %d bytes, %d remain",
          element.name, element.count, element.count * min_record, reader.remaining_bytes()));
    }
    // Records without properties hold no bytes: skip them rather than count to a header's
    // 10^15 (a 250-byte file used to keep a thread busy practically forever).
    if (element.properties.empty()) continue;
    const bool is_vertex = &element == vertex_element;
    const bool is_face = &element == face_element;
    if (is_vertex) ReserveAtMost(soup.positions, element.count, possible);
    if (is_face) ReserveAtMost(soup.start, element.count + 1, possible + 1);

    for (std::uint64_t record = 0; record < element.count; ++record) {
      auto read_failed = [&]() {
        if (!reader.bad_token().empty()) {
          return absl::InvalidArgumentError(
              absl::StrFormat("element '%s' record %d: %s is not a number", element.name, record,
                              Quote(reader.bad_token())));
        }
        return absl::InvalidArgumentError(
            absl::StrFormat("the data ends inside element '%s' (record %d of %d)", element.name,
                            record, element.count));
      };
      Vec3 position;
      for (int p = 0; p < static_cast<int>(element.properties.size()); ++p) {
        const PlyProperty& property = element.properties[p];
        double value = 0;
        if (!property.is_list) {
          if (!reader.Read(property.type, value)) return read_failed();
          if (is_vertex) {
            if (p == coordinate_property[0]) position.x = value;
            if (p == coordinate_property[1]) position.y = value;
            if (p == coordinate_property[2]) position.z = value;
          }
          continue;
        }
        double length_value = 0;
        if (!reader.Read(property.count_type, length_value)) return read_failed();
        // Range first: converting a double beyond int64's range (an ASCII "1e30") is undefined.
        if (!(length_value >= 0 && length_value < 0x1p63) ||
            length_value != std::trunc(length_value)) {
          return absl::InvalidArgumentError(
              absl::StrFormat("element '%s' record %d: invalid list length %g", element.name,
                              record, length_value));
        }
        const auto length = static_cast<std::uint64_t>(length_value);
        if (binary && length > reader.remaining_bytes() / PlyTypeSize(property.type)) {
          return read_failed();
        }
        const bool is_index_list = is_face && p == index_property;
        if (is_index_list && length < 3) {
          return absl::InvalidArgumentError(
              absl::StrFormat("face %d has %d vertices; at least 3 are needed", record, length));
        }
        for (std::uint64_t k = 0; k < length; ++k) {
          if (!reader.Read(property.type, value)) return read_failed();
          if (!is_index_list) continue;
          if (!(value >= 0 && value < static_cast<double>(num_vertices)) ||
              value != static_cast<double>(static_cast<std::int64_t>(value))) {
            return absl::InvalidArgumentError(
                absl::StrFormat("face %d references vertex %g, but the file has %d vertices",
                                record, value, num_vertices));
          }
          soup.corners.push_back(static_cast<VertexId>(value));
        }
        if (is_index_list) soup.ClosePolygon();
      }
      if (is_vertex) soup.positions.push_back(position);
    }
  }
  return absl::OkStatus();
}

// ---------------------------------------------------------------------------------------------
// STL, ASCII or binary. Every facet lists its own corners; corners at exactly the same position
// are welded into one vertex, numbered in order of first appearance.

class CornerWelder {
 public:
  explicit CornerWelder(PolygonSoup& soup) : soup_(soup) {}

  void Add(Vec3 p) {
    // -0 and +0 are the same position; compare by value, hash by bits.
    if (p.x == 0) p.x = 0;
    if (p.y == 0) p.y = 0;
    if (p.z == 0) p.z = 0;
    const auto [it, inserted] =
        index_of_.try_emplace(p, static_cast<VertexId>(soup_.positions.size()));
    if (inserted) soup_.positions.push_back(p);
    soup_.corners.push_back(it->second);
  }

 private:
  struct BitHash {
    std::size_t operator()(const Vec3& p) const {
      const auto bits = [](double d) { return std::bit_cast<std::uint64_t>(d); };
      std::uint64_t h = bits(p.x) * 0x9E3779B97F4A7C15ull;
      h ^= bits(p.y) + 0x7F4A7C159E3779B9ull + (h << 6) + (h >> 2);
      h ^= bits(p.z) + 0x94D049BB133111EBull + (h << 6) + (h >> 2);
      return static_cast<std::size_t>(h);
    }
  };
  struct BitEqual {
    bool operator()(const Vec3& a, const Vec3& b) const {
      return std::bit_cast<std::uint64_t>(a.x) == std::bit_cast<std::uint64_t>(b.x) &&
             std::bit_cast<std::uint64_t>(a.y) == std::bit_cast<std::uint64_t>(b.y) &&
             std::bit_cast<std::uint64_t>(a.z) == std::bit_cast<std::uint64_t>(b.z);
    }
  };
  PolygonSoup& soup_;
  std::unordered_map<Vec3, VertexId, BitHash, BitEqual> index_of_;
};

constexpr std::size_t kStlHeaderBytes = 84;    // 80-byte comment + uint32 triangle count
constexpr std::size_t kStlTriangleBytes = 50;  // normal, 3 corners (12 floats) + uint16

absl::Status ParseBinaryStl(std::string_view data, std::uint32_t num_triangles, PolygonSoup& soup) {
  CornerWelder welder(soup);
  soup.corners.reserve(3 * static_cast<std::size_t>(num_triangles));
  soup.start.reserve(static_cast<std::size_t>(num_triangles) + 1);
  const auto load_float = [](const char* p) {
    unsigned char bytes[4];
    std::memcpy(bytes, p, 4);
    if constexpr (std::endian::native == std::endian::big) std::reverse(bytes, bytes + 4);
    float value;
    std::memcpy(&value, bytes, 4);
    return static_cast<double>(value);
  };
  for (std::uint32_t t = 0; t < num_triangles; ++t) {
    const char* record = data.data() + kStlHeaderBytes + t * kStlTriangleBytes;
    for (int corner = 0; corner < 3; ++corner) {
      const char* p = record + 12 + 12 * corner;  // after the facet normal
      welder.Add({load_float(p), load_float(p + 4), load_float(p + 8)});
    }
    soup.ClosePolygon();
  }
  return absl::OkStatus();
}

absl::Status ParseAsciiStl(std::string_view text, PolygonSoup& soup) {
  CornerWelder welder(soup);
  LineReader reader(text);
  std::string_view line;
  std::vector<std::string_view> tokens;
  bool in_loop = false;
  std::size_t loop_corners = 0;
  while (reader.Next(line)) {
    Tokenize(line, tokens);
    if (tokens.empty()) continue;
    const std::string_view keyword = tokens[0];
    const std::size_t line_number = reader.line_number();
    if (keyword == "solid" || keyword == "endsolid" || keyword == "facet" ||
        keyword == "endfacet") {
      continue;
    } else if (keyword == "outer") {
      in_loop = true;
      loop_corners = 0;
    } else if (keyword == "vertex") {
      Vec3 p;
      if (!in_loop || tokens.size() < 4 || !ParseDouble(tokens[1], p.x) ||
          !ParseDouble(tokens[2], p.y) || !ParseDouble(tokens[3], p.z)) {
        return absl::InvalidArgumentError(
            absl::StrFormat("line %d: expected 'vertex x y z' inside an 'outer loop', got %s",
                            line_number, Quote(line)));
      }
      welder.Add(p);
      ++loop_corners;
    } else if (keyword == "endloop") {
      if (!in_loop || loop_corners < 3) {
        return absl::InvalidArgumentError(absl::StrFormat(
            "line %d: a facet needs at least 3 vertices, got %d", line_number, loop_corners));
      }
      soup.ClosePolygon();
      in_loop = false;
    } else {
      return absl::InvalidArgumentError(
          absl::StrFormat("line %d: unexpected %s", line_number, Quote(keyword)));
    }
  }
  if (in_loop) return absl::InvalidArgumentError("the file ends inside a facet");
  return absl::OkStatus();
}

absl::Status ParseStl(std::string_view data, PolygonSoup& soup) {
  if (data.empty()) return absl::InvalidArgumentError("the file is empty");
  std::optional<std::uint32_t> declared;
  if (data.size() >= kStlHeaderBytes) {
    unsigned char bytes[4];
    std::memcpy(bytes, data.data() + 80, 4);
    declared = static_cast<std::uint32_t>(bytes[0]) | static_cast<std::uint32_t>(bytes[1]) << 8 |
               static_cast<std::uint32_t>(bytes[2]) << 16 |
               static_cast<std::uint32_t>(bytes[3]) << 24;
  }
  // Some binary files start with "solid" too, so an exact binary size wins over the keyword.
  const auto binary_size = [](std::uint32_t n) {
    return kStlHeaderBytes + static_cast<std::uint64_t>(n) * kStlTriangleBytes;
  };
  if (declared && binary_size(*declared) == data.size()) {
    return ParseBinaryStl(data, *declared, soup);
  }
  const std::string_view stripped = StripSpace(data);
  if (stripped.substr(0, 5) == "solid") return ParseAsciiStl(data, soup);
  if (!declared) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "%d bytes is too short for binary STL and the file does not start with 'solid'",
        data.size()));
  }
  return absl::InvalidArgumentError(
      absl::StrFormat("binary STL declares %d triangles (%d bytes) but the file has %d bytes",
                      *declared, binary_size(*declared), data.size()));
}

// ---------------------------------------------------------------------------------------------
// Formats, triangulation, and the public entry points.

enum class MeshFormat { kObj, kOff, kPly, kStl };

std::optional<MeshFormat> MeshFormatFromName(std::string_view name) {
  if (!name.empty() && name.front() == '.') name.remove_prefix(1);
  std::string lower(name);
  for (char& c : lower) c = absl::ascii_tolower(static_cast<unsigned char>(c));
  if (lower == "obj") return MeshFormat::kObj;
  if (lower == "off") return MeshFormat::kOff;
  if (lower == "ply") return MeshFormat::kPly;
  if (lower == "stl") return MeshFormat::kStl;
  return std::nullopt;
}

std::string_view FormatLabel(MeshFormat format) {
  switch (format) {
    case MeshFormat::kObj:
      return "OBJ";
    case MeshFormat::kOff:
      return "OFF";
    case MeshFormat::kPly:
      return "PLY";
    case MeshFormat::kStl:
      return "STL";
  }
  return "";
}

// The extension of the file name in `path` (without the dot), or "" when it has none.
std::string ExtensionOf(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  if (!ext.empty()) ext.erase(0, 1);
  return ext;
}

absl::Status UnsupportedFormat(std::string_view what, std::string_view name) {
  std::string shown = "(no extension)";
  if (!name.empty()) {
    std::string dotted(name.front() == '.' ? "" : ".");
    dotted.append(name);
    shown = Quote(dotted);
  }
  return absl::InvalidArgumentError(absl::StrFormat(
      "%s: unsupported mesh format %s; supported formats are %s", what, shown, kSupportedFormats));
}

// `source` names the input in messages: "'bunny.obj'" or "the mesh data".
absl::StatusOr<TriangleMesh> ParseAndBuild(std::string_view bytes, MeshFormat format,
                                           std::string_view source) {
  PolygonSoup soup;
  absl::Status parsed;
  switch (format) {
    case MeshFormat::kObj:
      parsed = ParseObj(bytes, soup);
      break;
    case MeshFormat::kOff:
      parsed = ParseOff(bytes, soup);
      break;
    case MeshFormat::kPly:
      parsed = ParsePly(bytes, soup);
      break;
    case MeshFormat::kStl:
      parsed = ParseStl(bytes, soup);
      break;
  }
  if (parsed.ok() && bytes.empty()) parsed = absl::InvalidArgumentError("the file is empty");
  if (parsed.ok() && soup.num_polygons() == 0) {
    parsed = absl::InvalidArgumentError("the file contains no faces");
  }
  if (!parsed.ok()) {
    return absl::InvalidArgumentError(absl::StrFormat("cannot parse %s as %s: %s", source,
                                                      FormatLabel(format), parsed.message()));
  }

  // Fan triangulation from the first corner; a triangle stays as it is.
  std::vector<Triangle> triangles;
  triangles.reserve(soup.corners.size() - 2 * soup.num_polygons());
  bool split_polygons = false;
  for (std::size_t p = 0; p < soup.num_polygons(); ++p) {
    const std::size_t begin = soup.start[p], end = soup.start[p + 1];
    split_polygons |= end - begin > 3;
    for (std::size_t k = begin + 1; k + 1 < end; ++k) {
      triangles.push_back({soup.corners[begin], soup.corners[k], soup.corners[k + 1]});
    }
  }
  soup.corners = {};
  soup.start = {};
  absl::StatusOr<TriangleMesh> mesh =
      TriangleMesh::Create(std::move(soup.positions), std::move(triangles));
  if (!mesh.ok()) {
    return absl::Status(
        mesh.status().code(),
        absl::StrCat(std::string(source), " is not a valid mesh: ", mesh.status().message(),
                     split_polygons ? " (faces are numbered after splitting polygons into "
                                      "triangles)"
                                    : ""));
  }
  return mesh;
}

void AppendNumber(std::string& out, double value) {
  char buffer[32];
  // Shortest representation that reads back to the same double.
  const auto [end, error] = std::to_chars(buffer, buffer + sizeof(buffer), value);
  out.append(buffer, error == std::errc() ? end : buffer);
}

void AppendNumber(std::string& out, std::uint64_t value) {
  char buffer[24];
  const auto [end, error] = std::to_chars(buffer, buffer + sizeof(buffer), value);
  out.append(buffer, error == std::errc() ? end : buffer);
}

// The text formats' element lines: "PREFIX x y z" and "PREFIX i j k" with indices from
// `first_index` (OBJ counts from 1, OFF from 0).
void AppendTextElements(std::string& out, const TriangleMesh& mesh, std::string_view vertex_prefix,
                        std::string_view face_prefix, std::uint64_t first_index) {
  out.reserve(out.size() + 40 * mesh.num_vertices() + 24 * mesh.num_faces());
  for (const Vec3& p : mesh.positions()) {
    out += vertex_prefix;
    AppendNumber(out, p.x);
    out += ' ';
    AppendNumber(out, p.y);
    out += ' ';
    AppendNumber(out, p.z);
    out += '\n';
  }
  for (const Triangle& t : mesh.triangles()) {
    out += face_prefix;
    for (VertexId v : t) {
      out += ' ';
      AppendNumber(out, std::uint64_t{v} + first_index);
    }
    out += '\n';
  }
}

std::string EncodeObj(const TriangleMesh& mesh) {
  std::string out;
  AppendTextElements(out, mesh, "v ", "f", 1);
  return out;
}

std::string EncodeOff(const TriangleMesh& mesh) {
  std::string out = absl::StrFormat("OFF\n%d %d 0\n", mesh.num_vertices(), mesh.num_faces());
  AppendTextElements(out, mesh, "", "3", 0);
  return out;
}

std::string EncodePly(const TriangleMesh& mesh) {
  std::string out = absl::StrFormat(
      "ply\nformat binary_little_endian 1.0\nelement vertex %d\nproperty double x\n"
      "property double y\nproperty double z\nelement face %d\n"
      "property list uchar uint vertex_indices\nend_header\n",
      mesh.num_vertices(), mesh.num_faces());
  out.reserve(out.size() + 24 * mesh.num_vertices() + 13 * mesh.num_faces());
  for (const Vec3& p : mesh.positions()) {
    AppendLittleEndian(out, p.x);
    AppendLittleEndian(out, p.y);
    AppendLittleEndian(out, p.z);
  }
  for (const Triangle& t : mesh.triangles()) {
    AppendLittleEndian(out, std::uint8_t{3});
    for (VertexId v : t) AppendLittleEndian(out, static_cast<std::uint32_t>(v));
  }
  return out;
}

std::string EncodeBinaryStl(const TriangleMesh& mesh) {
  std::string out(80, ' ');
  out.replace(0, 10, "binary STL");
  out.reserve(kStlHeaderBytes + kStlTriangleBytes * mesh.num_faces());
  AppendLittleEndian(out, static_cast<std::uint32_t>(mesh.num_faces()));
  for (const Triangle& t : mesh.triangles()) {
    const Vec3 &a = mesh.position(t[0]), &b = mesh.position(t[1]), &c = mesh.position(t[2]);
    const Vec3 n = Cross(b - a, c - a);
    const double length = Norm(n);
    const Vec3 unit = length > 0 ? (1.0 / length) * n : Vec3{};
    for (const Vec3& p : {unit, a, b, c}) {
      AppendLittleEndian(out, static_cast<float>(p.x));
      AppendLittleEndian(out, static_cast<float>(p.y));
      AppendLittleEndian(out, static_cast<float>(p.z));
    }
    AppendLittleEndian(out, std::uint16_t{0});
  }
  return out;
}

}  // namespace

bool IsSupportedMeshFormat(std::string_view format) {
  return MeshFormatFromName(format).has_value();
}

absl::StatusOr<TriangleMesh> LoadMesh(const std::string& path) {
  const std::string extension = ExtensionOf(path);
  const std::optional<MeshFormat> format = MeshFormatFromName(extension);
  if (!format) return UnsupportedFormat(absl::StrCat("cannot load '", path, "'"), extension);

  ASSIGN_OR_RETURN(const std::string bytes, ReadFileBytes(path));
  return ParseAndBuild(bytes, *format, absl::StrCat("'", path, "'"));
}

absl::StatusOr<TriangleMesh> LoadMeshFromBytes(std::string_view bytes, std::string_view format) {
  const std::optional<MeshFormat> parsed_format = MeshFormatFromName(format);
  if (!parsed_format) return UnsupportedFormat("cannot load the mesh data", format);
  return ParseAndBuild(bytes, *parsed_format, "the mesh data");
}

namespace {

std::string Encode(const TriangleMesh& mesh, MeshFormat format) {
  switch (format) {
    case MeshFormat::kObj:
      return EncodeObj(mesh);
    case MeshFormat::kOff:
      return EncodeOff(mesh);
    case MeshFormat::kPly:
      return EncodePly(mesh);
    case MeshFormat::kStl:
      return EncodeBinaryStl(mesh);
  }
  return "";
}

}  // namespace

absl::Status WriteMesh(const TriangleMesh& mesh, const std::string& path) {
  const std::string extension = ExtensionOf(path);
  const std::optional<MeshFormat> format = MeshFormatFromName(extension);
  if (!format) return UnsupportedFormat(absl::StrCat("cannot write '", path, "'"), extension);
  return WriteFileBytes(path, Encode(mesh, *format));
}

absl::StatusOr<std::string> EncodeMesh(const TriangleMesh& mesh, std::string_view format) {
  const std::optional<MeshFormat> parsed_format = MeshFormatFromName(format);
  if (!parsed_format) return UnsupportedFormat("cannot encode the mesh", format);
  return Encode(mesh, *parsed_format);
}

}  // namespace geodesic
