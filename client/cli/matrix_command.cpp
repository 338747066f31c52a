#include "client/cli/matrix_command.h"

#include <iostream>
#include <memory>
#include <optional>
#include <vector>

#include "absl/strings/str_format.h"
#include "client/cli/arguments.h"
#include "client/cli/command_helpers.h"
#include "client/cli/progress.h"
#include "core/distance_query.h"
#include "core/field_io.h"
#include "core/parallel_for.h"
#include "core/prepared_mesh.h"

namespace geodesic::cli {

const char kMatrixDescription[] =
    "Computes the geodesic distance from each source (a row, in the order given) to each\n"
    "target (a column, in the order given) and writes the matrix to FILE:\n"
    "  .npy  NumPy float64 array of shape (sources, targets)\n"
    "  .csv  one line per source, one comma-separated value per target, 'inf' where unreached\n"
    "Row i equals 'geodesic compute' from source i alone with the same --target flags, bit for\n"
    "bit. Each row is one march, which stops once its targets are final (except open-boundary\n"
    "on a mesh with holes, which marches the whole mesh); the rows run in parallel.";

namespace {

constexpr absl::string_view kMatrix = "geodesic matrix";

}  // namespace

int RunMatrix(const GlobalOptions&, std::span<const std::string> args) {
  std::string mesh_path;
  ComputeFlags flags;
  ArgumentParser parser(std::string(kMatrix),
                        "MESH --source V ... [--source-point F:b0,b1,b2 ...]\n"
                        "       --target V ... [--target-point F:b0,b1,b2 ...]\n"
                        "       --method fmm|open-boundary [--lambda L] [--max-distance D] "
                        "--output FILE",
                        kMatrixDescription);
  parser.AddPositional("MESH", "mesh file (.obj, .off, .ply or .stl)", &mesh_path);
  AddComputeFlags(parser, flags, ComputeCommand::kMatrix);
  if (std::optional<int> exit = ParseOrExit(parser, kMatrix, args)) return *exit;
  absl::StatusOr<DistanceOptions> checked = CheckComputeFlags(flags, ComputeCommand::kMatrix);
  if (!checked.ok()) {
    return ReportUsageError(kMatrix, checked.status(), parser.UsageLine());
  }
  const DistanceOptions options = *checked;

  const Clock::time_point start = Clock::now();
  absl::StatusOr<TriangleMesh> loaded = LoadWithProgress(mesh_path);
  if (!loaded.ok()) return ReportFailure(kMatrix, loaded.status());
  for (std::size_t i = 0; i < flags.sources_in_order.size(); ++i) {
    if (absl::Status s = ValidateSurfacePoint(*loaded, flags.sources_in_order[i]); !s.ok()) {
      return ReportFailure(
          kMatrix, absl::InvalidArgumentError(absl::StrFormat("source %d: %s", i, s.message())));
    }
  }
  if (absl::Status s = ValidateTargets(*loaded, flags.targets); !s.ok()) {
    return ReportFailure(kMatrix, s);
  }
  std::shared_ptr<const PreparedMesh> prepared;
  {
    ProgressLine progress("preparing mesh");
    prepared = PreparedMesh::Create(*std::move(loaded));
  }

  const std::size_t rows = flags.sources_in_order.size();
  const std::size_t columns = flags.targets.size();
  std::vector<double> values(rows * columns);
  const Clock::time_point compute_start = Clock::now();
  {
    ProgressLine progress(absl::StrFormat("computing %d rows", rows));
    // One row per thread at a time, so a row's crossing tables are built on its own thread.
    absl::Status computed = ParallelFor(rows, 0, [&](std::size_t row) -> absl::Status {
      const SurfacePoint source = flags.sources_in_order[row];
      absl::StatusOr<DistanceAnswer> answer =
          AnswerDistanceQuery(*prepared, std::span(&source, 1), options,
                              ExecutionContext{.cancel = {}, .threads = 1}, flags.targets);
      if (!answer.ok()) return answer.status();
      std::copy(answer->distance().begin(), answer->distance().end(),
                values.begin() + static_cast<std::ptrdiff_t>(row * columns));
      return absl::OkStatus();
    });
    if (!computed.ok()) return ReportFailure(kMatrix, computed);
  }
  const double compute_ms = MillisecondsSince(compute_start);
  {
    ProgressLine progress(absl::StrCat("writing ", flags.output_path));
    if (absl::Status s = WriteMatrix(flags.output_path, rows, columns, values); !s.ok()) {
      return ReportFailure(kMatrix, s);
    }
  }
  std::cout << FormatMatrixSummary(
      options, mesh_path, rows, columns, values,
      absl::StrFormat("time: total %.1f ms, rows %.1f ms", MillisecondsSince(start), compute_ms),
      flags.output_path);
  return kExitSuccess;
}

}  // namespace geodesic::cli
