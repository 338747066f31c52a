// `geodesic fill`: a mesh with its holes filled by faired patches (fill_command.cpp).
#pragma once

#include <span>
#include <string>

#include "client/cli/commands.h"

namespace geodesic::cli {

int RunFill(const GlobalOptions& global, std::span<const std::string> args);

}  // namespace geodesic::cli
