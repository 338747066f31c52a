// Writing and reading per-vertex scalar fields in the formats the CLI promises.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/triangle_mesh.h"

namespace geodesic {

enum class FieldFormat {
  kText,  // .txt: one value per line in vertex order, "inf" for +inf, 17 significant digits
  kCsv,   // .csv: header "vertex,distance", then "i,value"
  kNpy,   // .npy: NumPy format 1.0, little-endian float64, shape (num_vertices,)
  kPly,   // .ply: binary little-endian PLY of the mesh with per-vertex float64 "distance" and
          //       uchar red/green/blue from a colour map (unreached vertices grey)
};

// InvalidArgument naming the extension when it is not one of .txt .csv .npy .ply.
absl::StatusOr<FieldFormat> FieldFormatFromPath(const std::string& path);

// `mesh` is required for kPly (its vertex count must match) and ignored otherwise.
// `index_column` names the first column of a .csv ("target" for values at targets).
absl::Status WriteField(const std::string& path, std::span<const double> values,
                        const TriangleMesh* mesh = nullptr,
                        std::string_view index_column = "vertex");

// A rows x columns matrix (row-major `values`): .npy as float64 of shape (rows, columns), .csv
// as one line per row of comma-separated values ('inf' where unreached, no header).
// InvalidArgument for another extension or a size mismatch.
absl::Status WriteMatrix(const std::string& path, std::size_t rows, std::size_t columns,
                         std::span<const double> values);

// One 0/1 per line.
absl::Status WriteMask(const std::string& path, std::span<const std::uint8_t> mask);

// Reads a .txt (one value per line, "inf" allowed) or .npy float64 field.
absl::StatusOr<std::vector<double>> ReadField(const std::string& path);

}  // namespace geodesic
