#include "client/cli/commands.h"

#include <iostream>

namespace geodesic::cli {

int ReportUsageError(absl::string_view command, const absl::Status& status,
                     absl::string_view usage_line) {
  // The reason comes last, so `tail -1` of stderr shows it.
  std::cerr << usage_line << command << ": " << status.message() << " (see '" << command
            << " --help')\n";
  return kExitUsage;
}

int ReportFailure(absl::string_view command, const absl::Status& status) {
  std::cerr << command << ": " << status.message() << "\n";
  return kExitFailure;
}

}  // namespace geodesic::cli
