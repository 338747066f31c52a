#include "bench/bench_common.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>

#include "absl/status/status.h"
#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "core/mesh_io.h"

namespace geodesic::bench {

std::string DefaultMeshDir() {
  if (const char* env = std::getenv("GEODESIC_MESHES"); env != nullptr && *env != '\0') return env;
#ifdef GEODESIC_SOURCE_DIR
  return (std::filesystem::path(GEODESIC_SOURCE_DIR).parent_path() / "shared" / "meshes").string();
#else
  return "../shared/meshes";
#endif
}

std::string DefaultExactCacheDir() {
#ifdef GEODESIC_BENCH_CACHE_DIR
  return GEODESIC_BENCH_CACHE_DIR;
#else
  return "exact-geodesics-cache";
#endif
}

absl::StatusOr<std::vector<MeshFile>> ListMeshFiles(const std::string& dir,
                                                    const std::vector<std::string>& only) {
  std::error_code ec;
  std::filesystem::directory_iterator it(dir, ec);
  if (ec) {
    return absl::NotFoundError(
        absl::StrFormat("cannot list mesh folder %s: %s", dir, ec.message()));
  }
  std::vector<MeshFile> all;
  for (const auto& entry : it) {
    if (!entry.is_regular_file()) continue;
    const std::filesystem::path& path = entry.path();
    std::string extension = path.extension().string();
    if (extension.empty()) continue;
    extension = absl::AsciiStrToLower(extension.substr(1));
    if (!IsSupportedMeshFormat(extension)) continue;
    all.push_back({path.stem().string(), path.string()});
  }
  std::sort(all.begin(), all.end(),
            [](const MeshFile& a, const MeshFile& b) { return a.name < b.name; });
  if (only.empty()) return all;
  std::vector<MeshFile> chosen;
  for (const std::string& name : only) {
    auto found =
        std::find_if(all.begin(), all.end(), [&](const MeshFile& m) { return m.name == name; });
    if (found == all.end()) {
      return absl::NotFoundError(absl::StrFormat("no mesh named '%s' in %s", name, dir));
    }
    chosen.push_back(*found);
  }
  return chosen;
}

std::uint64_t SplitMix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

double UnitFromHash(std::uint64_t x) {
  return static_cast<double>(SplitMix64(x) >> 11) * 0x1.0p-53;
}

VertexId SourceFromSeed(const TriangleMesh& mesh, std::uint64_t seed, int attempt) {
  const std::uint64_t n = mesh.num_vertices();
  std::uint64_t state =
      SplitMix64(seed) ^ SplitMix64(0x5EED0000ull + static_cast<std::uint64_t>(attempt));
  // Isolated vertices cannot be sources of a meaningful field: redraw (a mesh made only of
  // isolated vertices cannot be built, so some vertex has a face).
  for (int k = 0; k < 1000; ++k) {
    state = SplitMix64(state);
    const auto v = static_cast<VertexId>(state % n);
    if (!mesh.vertex_corners(v).empty()) return v;
  }
  for (VertexId v = 0; v < n; ++v) {
    if (!mesh.vertex_corners(v).empty()) return v;
  }
  return 0;
}

absl::StatusOr<HoledConfiguration> PunchHolesForSeed(const TriangleMesh& mesh, std::uint64_t seed,
                                                     int num_holes, double radius_fraction) {
  std::string last_error;
  for (int attempt = 0; attempt < kHoledSourceAttempts; ++attempt) {
    HolePunchOptions punch;
    punch.num_holes = num_holes;
    punch.radius_fraction = radius_fraction;
    punch.seed = seed;
    const VertexId source = SourceFromSeed(mesh, seed, attempt);
    punch.keep_vertex = source;
    absl::StatusOr<PunchedMesh> result = PunchHoles(mesh, punch);
    if (result.ok()) return HoledConfiguration{*std::move(result), source, attempt};
    last_error = std::string(result.status().message());
  }
  return absl::FailedPreconditionError("punching failed: " + last_error);
}

std::vector<double> ValueSpec::ForSeed(std::uint64_t seed, std::uint64_t salt) const {
  if (!is_range) return values;
  const double u = UnitFromHash(SplitMix64(seed) ^ salt);
  if (integer) {
    const auto lo = static_cast<long long>(std::llround(low));
    const auto hi = static_cast<long long>(std::llround(high));
    return {static_cast<double>(lo + static_cast<long long>(u * static_cast<double>(hi - lo + 1)))};
  }
  // Rounded to 4 decimals so the value prints exactly and joins across CSV files.
  return {std::round((low + u * (high - low)) * 1e4) / 1e4};
}

std::string ValueSpec::ToString() const {
  if (is_range) return absl::StrFormat("%g-%g", low, high);
  std::string out;
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i > 0) out += ",";
    out += absl::StrFormat("%g", values[i]);
  }
  return out;
}

absl::StatusOr<ValueSpec> ParseValueSpec(std::string_view text, bool integer) {
  ValueSpec spec;
  spec.integer = integer;
  auto parse = [&](std::string_view part, double& out) -> absl::Status {
    if (!absl::SimpleAtod(absl::string_view(part.data(), part.size()), &out) ||
        !std::isfinite(out) || out < 0 || (integer && out != std::floor(out))) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "'%s' in '%s' is not a non-negative %s", part, text, integer ? "integer" : "number"));
    }
    return absl::OkStatus();
  };
  const std::size_t colon = text.find_first_of(":-");
  if (colon != std::string_view::npos) {
    spec.is_range = true;
    if (absl::Status s = parse(text.substr(0, colon), spec.low); !s.ok()) return s;
    if (absl::Status s = parse(text.substr(colon + 1), spec.high); !s.ok()) return s;
    if (spec.high < spec.low) {
      return absl::InvalidArgumentError(absl::StrFormat("range '%s' is empty", text));
    }
    return spec;
  }
  for (const std::string& part : SplitList(text)) {
    double v;
    if (absl::Status s = parse(part, v); !s.ok()) return s;
    spec.values.push_back(v);
  }
  if (spec.values.empty()) return absl::InvalidArgumentError("empty value list");
  return spec;
}

std::vector<std::string> SplitList(std::string_view text, char separator) {
  std::vector<std::string> parts;
  // Debian's abseil has its own string_view type, distinct from std::string_view.
  const absl::string_view input(text.data(), text.size());
  for (absl::string_view part : absl::StrSplit(input, separator, absl::SkipWhitespace())) {
    parts.emplace_back(absl::StripAsciiWhitespace(part));
  }
  return parts;
}

double Median(std::vector<double> values) {
  std::erase_if(values, [](double v) { return !std::isfinite(v); });
  if (values.empty()) return std::nan("");
  std::sort(values.begin(), values.end());
  const std::size_t n = values.size();
  return n % 2 == 1 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

std::string Percent(double fraction, int digits) {
  if (std::isnan(fraction)) return "-";
  return absl::StrFormat("%.*f", digits, 100 * fraction);
}

std::string PercentSignificant(double fraction) {
  if (std::isnan(fraction)) return "-";
  return absl::StrFormat("%.3g", 100 * fraction);
}

std::string Fixed(double value, int digits) {
  if (std::isnan(value)) return "-";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  return absl::StrFormat("%.*f", digits, value);
}

void Table::PrintText(std::ostream& out) const {
  std::vector<std::size_t> width(header_.size(), 0);
  auto measure = [&](const std::vector<std::string>& row) {
    for (std::size_t c = 0; c < row.size() && c < width.size(); ++c) {
      width[c] = std::max(width[c], row[c].size());
    }
  };
  measure(header_);
  for (const auto& row : rows_) measure(row);
  auto print = [&](const std::vector<std::string>& row) {
    for (std::size_t c = 0; c < width.size(); ++c) {
      const std::string& cell = c < row.size() ? row[c] : std::string();
      if (c > 0) out << "  ";
      if (c == 0) {
        out << std::left << std::setw(static_cast<int>(width[c])) << cell;
      } else {
        out << std::right << std::setw(static_cast<int>(width[c])) << cell;
      }
    }
    out << std::left << '\n';
  };
  print(header_);
  std::size_t total = 0;
  for (std::size_t w : width) total += w;
  out << std::string(total + 2 * (width.size() - 1), '-') << '\n';
  for (const auto& row : rows_) print(row);
}

void Table::PrintMarkdown(std::ostream& out) const {
  auto print = [&](const std::vector<std::string>& row) {
    out << '|';
    for (std::size_t c = 0; c < header_.size(); ++c) {
      out << ' ';
      // A '|' inside a cell would end it: escape it.
      for (char ch : c < row.size() ? row[c] : std::string()) {
        if (ch == '|') out << '\\';
        out << ch;
      }
      out << " |";
    }
    out << '\n';
  };
  print(header_);
  out << '|';
  for (std::size_t c = 0; c < header_.size(); ++c) out << (c == 0 ? "---|" : "---:|");
  out << '\n';
  for (const auto& row : rows_) print(row);
}

absl::StatusOr<std::vector<std::vector<std::string>>> ReadCsv(const std::string& path) {
  std::ifstream in(path);
  if (!in) return absl::NotFoundError(absl::StrFormat("cannot open %s", path));
  std::vector<std::vector<std::string>> rows;
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    rows.push_back(absl::StrSplit(line, ','));
  }
  if (rows.empty()) return absl::InvalidArgumentError(absl::StrFormat("%s is empty", path));
  return rows;
}

void AppendFlatGrid(int n, std::vector<Vec3>& positions, std::vector<Triangle>& triangles) {
  const VertexId first = static_cast<VertexId>(positions.size());
  for (int j = 0; j <= n; ++j) {
    for (int i = 0; i <= n; ++i) positions.push_back({1.0 * i / n, 1.0 * j / n, 0.0});
  }
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const VertexId a = first + j * (n + 1) + i, b = a + 1, c = a + n + 2, d = a + n + 1;
      if ((i + j) % 2 == 0) {
        triangles.push_back({a, b, c});
        triangles.push_back({a, c, d});
      } else {
        triangles.push_back({a, b, d});
        triangles.push_back({b, c, d});
      }
    }
  }
}

}  // namespace geodesic::bench
