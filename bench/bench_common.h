// Pieces shared by the benchmark programs: finding the meshes, deterministic choices from a
// seed, value lists and ranges on the command line, and tables printed both for a terminal and
// as Markdown for docs/benchmarks.md.
#pragma once

#include <cstddef>
#include <cstdint>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "core/hole_punching.h"
#include "core/triangle_mesh.h"

namespace geodesic::bench {

// Where the shared test meshes live unless --meshes says otherwise: $GEODESIC_MESHES when set,
// else ../shared/meshes beside the checkout (resolved from the source directory at build time).
std::string DefaultMeshDir();
inline const std::string kDefaultMeshDir = DefaultMeshDir();

// The directory for cached exact fields chosen at configure time (inside the build directory).
std::string DefaultExactCacheDir();

struct MeshFile {
  std::string name;  // file name without extension, e.g. "bunny"
  std::string path;
};

// The mesh files (by supported extension) directly inside `dir`, sorted by name. When `only` is
// not empty, just those names, in the order given; NotFound names the first missing one.
absl::StatusOr<std::vector<MeshFile>> ListMeshFiles(const std::string& dir,
                                                    const std::vector<std::string>& only);

// SplitMix64 (Steele, Lea and Flood 2014): a fixed, portable mixing function, so a seed gives the
// same choices with every compiler and standard library (std::uniform_int_distribution does not).
std::uint64_t SplitMix64(std::uint64_t x);
// Uniform in [0, 1), from the top 53 bits of SplitMix64(x).
double UnitFromHash(std::uint64_t x);

// The source vertex of a benchmark seed: a vertex with at least one face, from
// SplitMix64(seed, attempt). Every program uses this, so exact fields cached by one are reused by
// the others. `attempt` > 0 gives alternatives when a seed's first choice cannot be used.
VertexId SourceFromSeed(const TriangleMesh& mesh, std::uint64_t seed, int attempt = 0);

// A holed mesh of a benchmark configuration: `num_holes` holes of radius `radius_fraction` x
// sqrt(area) punched from `seed`, kept clear of the seed's source vertex.
struct HoledConfiguration {
  PunchedMesh punched;  // kept_vertex is the source on the holed mesh
  VertexId source = 0;  // the source in the closed mesh
  int attempt = 0;      // the SourceFromSeed attempt that could be kept clear of the holes
};

// When the holes cannot avoid the seed's first source, the next SourceFromSeed attempts are
// tried (up to kHoledSourceAttempts), so every program holes a seed the same way.
inline constexpr int kHoledSourceAttempts = 4;
absl::StatusOr<HoledConfiguration> PunchHolesForSeed(const TriangleMesh& mesh, std::uint64_t seed,
                                                     int num_holes, double radius_fraction);

// A command-line value: a single number "3", a list "1,3,5" (every value is run) or a range
// "1:5" / "0.03-0.12" (each seed draws one value in it).
struct ValueSpec {
  std::vector<double> values;  // the list; one entry for a single number
  bool is_range = false;
  double low = 0, high = 0;
  bool integer = false;  // integer ranges draw whole numbers in [low, high]

  // The values to run for `seed`: the list, or one value drawn from the range with `salt`.
  std::vector<double> ForSeed(std::uint64_t seed, std::uint64_t salt) const;
  std::string ToString() const;
};
absl::StatusOr<ValueSpec> ParseValueSpec(std::string_view text, bool integer);
// The salts with which a seed draws its number of holes and their radius from ranges, shared so
// that every program holes a seed the same way.
inline constexpr std::uint64_t kHolesCountSalt = 0x40125A17ull;
inline constexpr std::uint64_t kHoleRadiusSalt = 0x7AD105ull;

std::vector<std::string> SplitList(std::string_view text, char separator = ',');

// Median of the finite values (NaN when there are none).
double Median(std::vector<double> values);

// Formats a fraction as a percentage with `digits` decimals ("0.123"), "-" for NaN.
std::string Percent(double fraction, int digits = 3);
// A fraction as a percentage with 3 significant digits ("0.0273", "0.744", "4.4e-05"), so small
// errors stay readable; "-" for NaN.
std::string PercentSignificant(double fraction);
// The flat unit square in n x n cells of two triangles (n >= 1), the diagonal alternating from
// cell to cell; vertex (i, j) is at (i / n, j / n, 0) with index j * (n + 1) + i. Appended to
// `positions` and `triangles`.
void AppendFlatGrid(int n, std::vector<Vec3>& positions, std::vector<Triangle>& triangles);

// Fixed-point with `digits` decimals, "-" for NaN, "inf" for infinity.
std::string Fixed(double value, int digits);

// A table of strings: the first column left-aligned, the others right-aligned.
class Table {
 public:
  explicit Table(std::vector<std::string> header) : header_(std::move(header)) {}
  void AddRow(std::vector<std::string> row) { rows_.push_back(std::move(row)); }
  std::size_t num_rows() const { return rows_.size(); }
  void PrintText(std::ostream& out) const;
  void PrintMarkdown(std::ostream& out) const;

 private:
  std::vector<std::string> header_;
  std::vector<std::vector<std::string>> rows_;
};

// Reads a CSV file written by these programs (a header line, no quoting) as rows of fields.
absl::StatusOr<std::vector<std::vector<std::string>>> ReadCsv(const std::string& path);

}  // namespace geodesic::bench
