// `geodesic matrix MESH`: distances from each source to each target of a local mesh, one march
// per source on every hardware thread (matrix_command.cpp). The remote form, on a stored mesh,
// is in remote_commands.cpp.
#pragma once

#include <span>
#include <string>

#include "client/cli/commands.h"

namespace geodesic::cli {

int RunMatrix(const GlobalOptions& global, std::span<const std::string> args);

// The description both forms print with --help.
extern const char kMatrixDescription[];

}  // namespace geodesic::cli
