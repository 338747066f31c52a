// `geodesic render`: pictures of per-vertex fields on a mesh (render_command.cpp).
#pragma once

#include <span>
#include <string>

#include "client/cli/commands.h"

namespace geodesic::cli {

int RunRender(const GlobalOptions& global, std::span<const std::string> args);

}  // namespace geodesic::cli
