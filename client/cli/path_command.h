// `geodesic path MESH`: the geodesic path from each target back to its nearest source, along
// the field of the method asked for (path_command.cpp). The remote form, on a stored mesh, is
// in remote_commands.cpp.
#pragma once

#include <span>
#include <string>

#include "client/cli/commands.h"
#include "core/distance_query.h"
#include "core/geodesic_path.h"

namespace geodesic::cli {

int RunPath(const GlobalOptions& global, std::span<const std::string> args);

// The description both forms print with --help.
extern const char kPathDescription[];

// What a finished `path` prints to stdout: one line per path with its length, how much of it
// crosses holes and the field's value at the target; `time_line` as for compute.
std::string FormatPathSummary(const DistanceOptions& options, const std::string& mesh,
                              std::span<const GeodesicPath> paths, const std::string& time_line,
                              const std::string& output_path);

}  // namespace geodesic::cli
