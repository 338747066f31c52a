// Writing and reading per-vertex scalar fields in the formats the CLI promises.
#pragma once

#include <cstdint>
#include <span>
#include <string>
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
absl::Status WriteField(const std::string& path, std::span<const double> values,
                        const TriangleMesh* mesh = nullptr);

// One 0/1 per line.
absl::Status WriteMask(const std::string& path, std::span<const std::uint8_t> mask);

// Reads a .txt (one value per line, "inf" allowed) or .npy float64 field.
absl::StatusOr<std::vector<double>> ReadField(const std::string& path);

}  // namespace geodesic
